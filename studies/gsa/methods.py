"""The methods: SALib's Morris and Sobol (Saltelli's scheme on a scrambled
Sobol' sequence), and DGSM from exact gradients.

Each method draws its design from the seed alone (``sample``) and computes
the indices of one output from the rows sorted by sample id (``analyze``),
so the indices depend on the seed and the sample count only.

What a failed sample does to each method (it is never dropped silently):

- Morris: a trajectory with a sample that failed gives no elementary
  effects; the others are a valid, smaller Morris design, analysed as such
  (the number of trajectories left is reported);
- Sobol: the estimators need every sample of the Saltelli matrices, and
  nothing is imputed: the output's analysis is refused (indices None);
- DGSM: the base points are independent draws; the failed ones are left out
  of the means (reported), which biases the indices only if the failures
  cluster in a region of the inputs.

DGSM (Sobol' & Kucherenko 2009): nu_i = E[(df/dx_i)^2] (``vi``) and the
bound on the total index ST_i <= C_i*nu_i/V (``dgsm``), C_i the Poincare
constant of the input's distribution (:attr:`studies.gsa.inputs.Input.poincare`)
and V the output's variance.  Its confidence interval is a bootstrap of the
bound itself (SALib's ``dgsm.analyze`` bootstraps nu_i but reports it as the
bound's interval).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from tmeasy_sym.errors import ParameterError
from tmeasy_sym.extras import require_extra

from .inputs import InputSpace

#: Bootstrap resamples of the confidence intervals, and their level.
RESAMPLES = 1000
CONF_LEVEL = 0.95
#: Grid levels of Morris's design.
MORRIS_LEVELS = 4
#: The index each method ranks the inputs by.
RANK_KEY = {"morris": "mu_star", "sobol": "ST", "dgsm": "dgsm"}
#: The keys of each method's indices.
KEYS = {
    "morris": ("mu_star", "sigma", "mu_star_conf", "mu"),
    "sobol": ("S1", "S1_conf", "ST", "ST_conf"),
    "dgsm": ("dgsm", "dgsm_conf", "vi", "vi_std"),
}
#: What needs the extra ``gsa`` (SALib, SciPy, Dask), in its error message.
NEEDS = "the global sensitivity analysis (studies.gsa)"


def gsa_module(module: str):
    """``module`` of the extra ``gsa`` (SALib, SciPy), imported at its point of use.

    Raises
    ------
    tmeasy_sym.errors.MissingExtraError
        It is not installed; the message holds ``pip install "tmeasy-sym[gsa]"``.
    """
    return require_extra(module, "gsa", NEEDS)


@dataclass(frozen=True, slots=True)
class Analysis:
    """The indices of one output: ``indices`` {input: {key: value}}, and notes."""

    indices: dict[str, dict[str, float | None]]
    used: int
    failed: int
    note: str = ""


def sample_count(method: str, k: int, n: int) -> int:
    """Samples of a design of ``n`` trajectories or base samples in ``k`` inputs."""
    if method == "morris":
        return n * (k + 1)
    if method == "sobol":
        return n * (k + 2)
    return n


def check_design(method: str, space: InputSpace, n: int) -> None:
    """Refuse designs the method cannot use."""
    if method not in KEYS:
        raise ParameterError("--method", method, "must be morris, sobol or dgsm")
    low = 2 if method == "morris" else 4
    if not isinstance(n, int) or n < low:
        what = "--trajectories" if method == "morris" else "--samples"
        raise ParameterError(what, n, f"must be an integer >= {low} for {method}")
    if method == "morris" and any(i.dist != "unif" for i in space.inputs):
        bad = [i.name for i in space.inputs if i.dist != "unif"]
        raise ParameterError(
            "--method", method, f"Morris's grid reaches the quantiles 0 and 1: {bad} need bounds"
        )


def sample(method: str, space: InputSpace, n: int, seed: int) -> np.ndarray:
    """The design, (samples, inputs), from the seed alone."""
    morris, sobol = gsa_module("SALib.sample.morris"), gsa_module("SALib.sample.sobol")
    scale_samples = gsa_module("SALib.util").scale_samples
    qmc = gsa_module("scipy.stats").qmc

    problem = space.problem()
    with warnings.catch_warnings():  # SALib and scipy warn on N not a power of 2
        warnings.simplefilter("ignore")
        if method == "morris":
            return morris.sample(problem, n, num_levels=MORRIS_LEVELS, seed=seed)
        if method == "sobol":
            return sobol.sample(problem, n, calc_second_order=False, scramble=True, seed=seed)
        unit = qmc.Sobol(d=len(space.inputs), scramble=True, seed=seed).random(n)
    return scale_samples(unit, problem)


def analyze(method, space, X, Y, G, ok, seed) -> Analysis:
    """The indices of one output from the design X, values Y, gradients G, mask ok."""
    if not ok.any():
        return _empty(method, space, 0, int((~ok).sum()), "every sample failed")
    if method == "morris":
        return _morris(space, X, Y, ok, seed)
    if method == "sobol":
        return _sobol(space, Y, ok, seed)
    return _dgsm(space, Y, G, ok, seed)


def _empty(method, space, used, failed, note) -> Analysis:
    indices = {n: dict.fromkeys(KEYS[method]) for n in space.names}
    return Analysis(indices, used, failed, note)


def _morris(space, X, Y, ok, seed) -> Analysis:
    morris = gsa_module("SALib.analyze.morris")

    k = len(space.inputs)
    whole = ok.reshape(-1, k + 1).all(axis=1)
    keep = np.repeat(whole, k + 1)
    note = f"{int((~whole).sum())} of {whole.size} trajectories dropped (a failed sample)"
    if whole.sum() < 2:
        return _empty("morris", space, 0, int((~ok).sum()), note + "; fewer than 2 left")
    res = morris.analyze(
        space.problem(),
        X[keep],
        Y[keep],
        num_resamples=RESAMPLES,
        conf_level=CONF_LEVEL,
        num_levels=MORRIS_LEVELS,
        seed=np.random.default_rng(seed),
    )
    indices = {
        n: {key: float(res[key][i]) for key in KEYS["morris"]} for i, n in enumerate(space.names)
    }
    return Analysis(indices, int(keep.sum()), int((~ok).sum()), note if (~whole).any() else "")


def _sobol(space, Y, ok, seed) -> Analysis:
    sobol = gsa_module("SALib.analyze.sobol")

    if not ok.all():
        failed = int((~ok).sum())
        note = f"refused: {failed} of {ok.size} samples failed and Sobol needs them all"
        return _empty("sobol", space, 0, failed, note)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = sobol.analyze(
            space.problem(),
            Y,
            calc_second_order=False,
            num_resamples=RESAMPLES,
            conf_level=CONF_LEVEL,
            seed=np.random.default_rng(seed),  # SALib's sobol skips a falsy seed (0)
        )
    indices = {
        n: {key: float(res[key][i]) for key in KEYS["sobol"]} for i, n in enumerate(space.names)
    }
    return Analysis(indices, int(ok.size), 0)


def _dgsm(space, Y, G, ok, seed) -> Analysis:
    Y, G = Y[ok], G[ok]
    C = np.array([i.poincare for i in space.inputs])
    V = float(np.var(Y))
    if not V > 0:
        return _empty("dgsm", space, int(ok.sum()), int((~ok).sum()), "the output is constant")
    nu = np.mean(G**2, axis=0)
    rng = np.random.default_rng(seed)
    picks = rng.integers(0, Y.size, size=(RESAMPLES, Y.size))
    with np.errstate(divide="ignore", invalid="ignore"):
        boot = np.array([np.mean(G[p] ** 2, axis=0) * C / np.var(Y[p]) for p in picks])
    boot = boot[np.all(np.isfinite(boot), axis=1)]  # resamples of one repeated point
    z = gsa_module("scipy.stats").norm.ppf(0.5 + CONF_LEVEL / 2)
    values = {
        "dgsm": nu * C / V,
        "dgsm_conf": z * boot.std(axis=0, ddof=1) if len(boot) > 1 else np.full(C.size, np.nan),
        "vi": nu,
        "vi_std": np.std(G**2, axis=0),
    }
    indices = {
        n: {key: float(values[key][i]) for key in KEYS["dgsm"]} for i, n in enumerate(space.names)
    }
    failed = int((~ok).sum())
    note = f"{failed} failed base points left out" if failed else ""
    return Analysis(indices, int(ok.sum()), failed, note)


def ranking(method: str, indices: dict) -> list[str]:
    """Inputs by decreasing rank index (None last), ties in input order."""
    key = RANK_KEY[method]

    def order(name):
        value = indices[name][key]
        return np.inf if value is None else -value

    return sorted(indices, key=order)
