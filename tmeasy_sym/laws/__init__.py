"""The laws under the parameters: pure functions of numbers or CasADi expressions.

The load dependence of the characteristic values, the smooth regularizations,
the names of the characteristic's shapes and the quasi-static wheel loads of
the two-track vehicle. They know no parameter object, so
:mod:`tmeasy_sym.params` validates against them and :mod:`tmeasy_sym.model`
builds on them (docs/architecture.md). ``tmeasy_sym.model.load``,
``.smooth`` and ``.vehicle_loads`` re-export them under their former names.
"""
