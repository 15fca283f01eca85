"""Draw the figures of the home page and the gallery (run by mkdocs-gen-files).

Every figure is drawn when the site is built, by the ``tmeasy`` command that
draws it for a user (``tmeasy COMMAND ... --plot FILE.png``, run in this
process through :func:`tmeasy_sym.cli.main.main`), so the pictures are the
code's and cannot go stale.  A command that fails stops the build.  The
figures go to ``figures/NAME.png``; this script also writes ``gallery.md``.

The options are the commands' defaults, except where a default costs much of
the build: the sweep runs three values of vN, and the two-track
minimum-distance stop starts from 5 m/s on a mesh of 20 intervals, on
mu-split to show the steering (10 to 25 s on a shared 2-core machine; from
10 m/s it took over three minutes).
"""

from __future__ import annotations

import contextlib
import importlib.util
import io
import logging
import shlex
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import mkdocs_gen_files

from tmeasy_sym.cli.main import main
from tmeasy_sym.params.io_tir import tir_path

log = logging.getLogger("mkdocs.plugins.gen_figures")


@dataclass(frozen=True, slots=True, kw_only=True)
class Figure:
    """One figure: its file name, the command that draws it and what it shows."""

    name: str
    title: str
    args: tuple[str, ...]
    text: str
    #: The arguments as a user types them, where they differ from ``args``
    #: (``{tmp}`` in ``args`` is the build's scratch folder).
    shown: tuple[str, ...] = ()
    #: A command without ``--plot`` that writes its figure into ``--out DIR``:
    #: the figure's file name there.
    chart: str = ""
    #: The module the command needs (an optional extra); missing, the figure is left out.
    needs: str = ""

    def command(self) -> str:
        """The command line a user types to draw it."""
        words = ["tmeasy", *(self.shown or self.args)]
        return shlex.join(words if self.chart else [*words, "--plot", f"{self.name}.png"])

    def available(self) -> bool:
        """Whether the command can run here (its optional extra is installed)."""
        return not self.needs or importlib.util.find_spec(self.needs) is not None


FIGURES = (
    Figure(
        name="hill",
        title="Braking to stand-still on a hill (the paper's Fig. 5)",
        args=("hill",),
        text="The quarter car on the 15 degree hill: it rolls back, drives up, brakes "
        "to stand-still at 6 s and holds with the brake; the patch creeps down at "
        "the creep slip until the brake is released at 98 s.  The bottom row is "
        "the hold the right column skips: the distance crept downhill [mm] grows "
        "linearly and the creep velocity settles at its mean (about 0.58 mm/s) "
        "once the oscillation of Fx has died out.  See [the quarter car](model/quarter_car.md).",
    ),
    Figure(
        name="curves",
        title="Steady-state characteristic and friction ellipse",
        args=("curves",),
        text="Fx over the longitudinal slip sx, Fy over the lateral slip sy at the "
        "nominal load, and the combined force for rings of constant normalized slip. "
        "See [the characteristic](model/characteristic.md) and "
        "[combined slip](model/slip.md).",
    ),
    Figure(
        name="parking",
        title="Bore torque of a standing wheel",
        args=("parking",),
        text="Left: the bore torque of a wheel steered at stand-still through "
        "+-30 degrees, a hysteresis loop.  Right: a steering held by a constant "
        "torque creeps at the rate of the closed form (dashed).  See "
        "[bore torque and parking](model/bore.md).",
    ),
    Figure(
        name="contact",
        title="Contact geometry on a bump",
        args=("contact", "--road", "bump:0.05,0.5@1"),
        text="A wheel pushed over a 5 cm, 0.5 m bump: the raw road below the wheel "
        "centre against the track plane and normal of the four-point contact, and "
        "the equivalent deflection.  See [contact geometry](model/contact.md).",
    ),
    Figure(
        name="ride-hill-bump",
        title="Vertical quarter car: Fig. 5 with a bump",
        args=("ride", "--maneuver", "hill-bump"),
        text="The paper's hill program with vertical dynamics, and a 2 cm bump that "
        "the car crosses while it slides with the wheel locked.",
    ),
    Figure(
        name="ride-step",
        title="Vertical quarter car: a step",
        args=("ride", "--maneuver", "step"),
        text="Rolling freely at 5 m/s over a 5 cm step: forces, heave of chassis and "
        "wheel, tire deflection.",
    ),
    Figure(
        name="ride-jump",
        title="Vertical quarter car: a jump",
        args=("ride", "--maneuver", "jump"),
        text="Rolling at 15 m/s over a 5 cm bump: the wheel leaves the road "
        "(zero normal force) and lands again.",
    ),
    Figure(
        name="vehicle-hill",
        title="Two-track vehicle: Fig. 5 on four wheels",
        args=("vehicle", "--maneuver", "hill"),
        text="Chrono's HMMWV on four dynamic tires runs the hill program: path, "
        "speeds, steering, slips and the four brake torques.  See "
        "[the two-track vehicle](model/vehicle.md).",
    ),
    Figure(
        name="vehicle-side-slope",
        title="Two-track vehicle: parked across a side slope",
        args=("vehicle", "--maneuver", "side-slope"),
        text="Every brake holds on a 15 degree side slope, and the vehicle still "
        "creeps slowly sideways down the slope: the path seen from above (equal "
        "scales, mm), the distance crept and the creep velocity (about 1.7 mm/s), "
        "the lateral forces that hold it and the brake torques.  See "
        "[the two-track vehicle](model/vehicle.md).",
    ),
    Figure(
        name="vehicle-mu-split-abs",
        title="Two-track vehicle: ABS braking on mu-split",
        args=("vehicle", "--maneuver", "mu-split-abs"),
        text="Straight braking from 20 m/s with friction 0.8 on the left and 0.2 on "
        "the right, ABS on every wheel and a driver holding the lane: the steering "
        "angle counters the yaw moment of the unequal brake forces.",
    ),
    Figure(
        name="vehicle-curve",
        title="Two-track vehicle: braking in a curve",
        args=("vehicle", "--maneuver", "curve"),
        text="A steady left turn of radius 100 m at 15 m/s, then ABS braking in the "
        "turn to stand-still.",
    ),
    Figure(
        name="sweep-vN",
        title="Sweep of the fictitious velocity vN",
        args=("sweep", "--param", "vN", "--values", "0.005,0.01,0.02"),
        text="The hill's creep, hold frequency, decay and stop position, the hold "
        "force and the optimal braking distance for three values of vN, against "
        "the closed-form predictions (dashed): the creep is proportional to vN.  "
        "See [sensitivities](studies.md).",
    ),
    Figure(
        name="sweep-cx",
        title="Sweep of the longitudinal tire stiffness cx",
        args=("sweep", "--param", "cx", "--values", "1e5,4e5,1.6e6", "--no-braking"),
        text="The same panels over cx (the second sweep `tmeasy study` draws; the "
        "braking OCP left out here): the creep does not depend on cx, the hold "
        "oscillates faster on a stiffer tire.  See [sensitivities](studies.md).",
    ),
    Figure(
        name="braking",
        title="Minimum-distance braking of the quarter car",
        args=("braking", "--v0", "10"),
        text="The optimal control (IPOPT) from 10 m/s on a level road against the "
        "locked wheel and a slip controller: speeds, slip, force and brake torque. "
        "See [the braking OCP](ocp.md).",
    ),
    Figure(
        name="braking-two-track",
        title="Minimum-distance stop of the two-track vehicle on mu-split",
        args=(
            "braking",
            "--vehicle",
            "two-track",
            "--v0",
            "5",
            "--nodes",
            "20",
            "--mu-split",
            "1,0.5",
        ),
        text="Four brake torques and the steering angle, optimized from 5 m/s with "
        "friction 1 on the left and 0.5 on the right: the left wheels brake "
        "harder, and the steering holds the lane.  See "
        "[the two-track OCP](ocp.md#two-track).",
    ),
    Figure(
        name="fit",
        title="TMeasy fitted to a Magic Formula file",
        args=("fit", "--tir", str(tir_path("HMMWV_Pac02Tire.tir")), "--out", "{tmp}/fit.toml"),
        shown=("fit", "--tir", "HMMWV_Pac02Tire.tir", "--out", "fit.toml"),
        text="Chrono's HMMWV PAC2002 file (shipped in `tmeasy_sym/params/tir_files`) "
        "against the TMeasy set fitted to it, per load: the Magic Formula's "
        "curves and the fitted ones.  See [the fit](model/fit.md), which also "
        "says where the two forms cannot agree.",
    ),
    Figure(
        name="gsa-creep",
        title="Global sensitivity of the creep (Morris)",
        args=(
            "gsa",
            "--method",
            "morris",
            "--outputs",
            "creep_velocity_mm_s",
            "--trajectories",
            "4",
            "--out",
            "{tmp}/gsa",
        ),
        shown=(
            "gsa",
            "--method",
            "morris",
            "--outputs",
            "creep_velocity_mm_s",
            "--trajectories",
            "4",
            "--out",
            "gsa",
        ),
        chart="creep_velocity_mm_s.png",
        needs="SALib",
        text="The Morris screening of the hill's creep velocity over the model's "
        "values (4 trajectories here, to keep the build short): the mean "
        "absolute elementary effect mu* of each input with its 95 % bootstrap "
        "interval; `tmeasy gsa` writes one such chart per output into `--out`, "
        "with `report.md` and `indices.json`.  See [global sensitivity](gsa.md).",
    ),
)


def draw(figure: Figure, folder: Path) -> bytes:
    """Run the figure's command with ``--plot`` into ``folder``; the PNG's bytes."""
    args = [a.replace("{tmp}", str(folder)) for a in figure.args]
    if figure.chart:  # the command writes its figure into its --out folder
        path = Path(args[args.index("--out") + 1]) / figure.chart
        argv = [*args, "--quiet"]
    else:
        path = folder / f"{figure.name}.png"
        argv = [*args, "--plot", str(path), "--quiet"]
    started = time.perf_counter()
    with contextlib.redirect_stdout(io.StringIO()):
        status = main(argv)
    if status != 0:
        raise RuntimeError(f"`{figure.command()}` exited with status {status} (see above)")
    log.info("%s drawn in %.1f s", figure.name, time.perf_counter() - started)
    return path.read_bytes()


def gallery() -> str:
    """The Markdown of the gallery page."""
    parts = [
        "# Gallery\n",
        "Every figure the `tmeasy` commands draw, drawn by those commands when this "
        "site was built (`docs/gen_figures.py`).  Each one shows the command line "
        "that draws it; `--plot` takes any figure suffix (`.png`, `.pdf`, `.svg`).\n",
        "The vN and cx study (`tmeasy study`) draws the two sweep figures below.\n",
    ]
    for figure in FIGURES:
        if not figure.available():
            parts.append(f"## {figure.title} {{#{figure.name}}}\n")
            parts.append(f"Not drawn in this build: `{figure.command()}` needs "
                         f"the optional extra that provides `{figure.needs}`.\n")  # fmt: skip
            continue
        parts.append(f"## {figure.title} {{#{figure.name}}}\n")
        parts.append(figure.text + "\n")
        parts.append(f"```sh\n{figure.command()}\n```\n")
        parts.append(f"![{figure.title}](figures/{figure.name}.png)\n")
    return "\n".join(parts)


with tempfile.TemporaryDirectory(prefix="tmeasy-figures-") as tmp:
    for figure in FIGURES:
        if not figure.available():
            log.warning("%s needs %s, not installed: left out", figure.name, figure.needs)
            continue
        data = draw(figure, Path(tmp))
        with mkdocs_gen_files.open(f"figures/{figure.name}.png", "wb") as handle:
            handle.write(data)

with mkdocs_gen_files.open("gallery.md", "w") as page:
    page.write(gallery())
mkdocs_gen_files.set_edit_path("gallery.md", "gen_figures.py")
