"""SUNDIALS' messages: kept off stderr where the library handles the failure,
and folded into one line with the return flag.

- captured() keeps the calling thread's writes to sys.stderr, lets other
  threads' through and puts sys.stderr back;
- an IDAS failure inside it prints nothing, and failure() gives SUNDIALS'
  reason with the flag;
- a command whose integration fails prints one line and exits with 3.
"""

from __future__ import annotations

import sys
import threading

import casadi as ca
import pytest

from tmeasy_sym.cli.main import main
from tmeasy_sym.sundials import captured, failure


def test_the_calling_threads_writes_are_kept_and_others_pass(capsys):
    before = sys.stderr
    passed = threading.Event()

    def other():
        print("from another thread", file=sys.stderr)
        passed.set()

    with captured() as lines:
        print("from this thread", file=sys.stderr)
        worker = threading.Thread(target=other)
        worker.start()
        worker.join()
        with captured() as inner:  # nested: the outer list
            print("nested", file=sys.stderr)
    assert passed.is_set()
    assert inner is lines and "".join(lines) == "from this thread\nnested\n"
    assert sys.stderr is before
    assert capsys.readouterr().err == "from another thread\n"


def test_an_idas_failure_prints_nothing_and_gives_its_reason_with_the_flag(capsys):
    x = ca.SX.sym("x")
    blow_up = ca.integrator("blow_up", "idas", {"x": x, "ode": x**2}, 0.0, [1.0, 2.0],
                            {"max_num_steps": 50})  # fmt: skip
    with pytest.raises(RuntimeError) as err, captured() as lines:
        blow_up(x0=1.0)
    assert capsys.readouterr().err == ""
    text = failure(err.value, lines)
    assert text.startswith("At t = ") and "mxstep steps taken before reaching tout" in text
    assert text.endswith("(IDASolve: IDA_TOO_MUCH_WORK)") and ", ," not in text


def test_failure_without_a_reason_or_flag_is_the_error_on_one_line():
    assert failure(RuntimeError('x returned "IDA_ERR_FAIL". More'), []) == "x: IDA_ERR_FAIL"
    assert failure(RuntimeError("a\n  b"), []) == "a b"


def test_a_failed_integration_exits_3_with_one_line(capsys):
    assert main(["hill", "--method", "idas", "--set", "cx=1e10"]) == 3
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("tmeasy hill: IDAS failed in phase")
    assert "(IDACalcIC: IDA_CONV_FAIL)" in err and "casadi" not in err
