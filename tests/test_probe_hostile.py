"""Regression tests of issue 32 (a hostile-input probe): each defect's class, by one test.

Tracebacks from the CLI (files that are not UTF-8, devices, FIFOs, absurd durations, a
robot without mass), interrupts, files and folders (sizes, names, ``--out``), misleading
messages. From the CLI every refusal is one line ``uwrctl: error: ...``, exit 2, and
nothing written.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from cli_checks import one_error

from uwrctl_pin.exceptions import ParameterError, ScenarioError, UwrctlError
from uwrctl_pin.robot.bundled import bundled_robot_urdf

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = Path(sys.executable).with_name("uwrctl")  # the console script
HANG = 300  # s: only a hang gets this far


def walk(cli, scenario, *options):
    """``uwrctl walk SCENARIO --no-replay --out out/ID OPTIONS`` (ID fixed)."""
    return cli("walk", scenario, "--no-replay", "--out", "out/walk", *options)


# ------------------------------------------------------------------ 1. tracebacks
@pytest.mark.parametrize("content", [b'name = "caf\xe9"\n', bytes(range(256)) * 4],
                         ids=["latin-1", "random-bytes"])
@pytest.mark.parametrize("command", ["walk", "run"])
def test_a_scenario_that_is_not_utf8_is_one_line_naming_the_byte(cli, tmp_path, command,
                                                                 content):
    (tmp_path / "x.toml").write_bytes(content)
    status, _, err = walk(cli, "x.toml") if command == "walk" else cli("run", "x.toml")
    one_error(status, err, "x.toml", "not UTF-8", "byte")
    assert not (tmp_path / "out").exists() and not (tmp_path / "results").exists()


@pytest.mark.parametrize("kind", ["device", "fifo", "folder"])
@pytest.mark.parametrize("command", ["walk", "run"])
def test_a_scenario_that_is_no_regular_file_is_refused_unread(cli, tmp_path, command, kind):
    # a symlink to /dev/zero was read until memory ran out; a FIFO's open blocks
    target = tmp_path / "x.toml"
    if kind == "device":
        target.symlink_to("/dev/zero")
    elif kind == "fifo":
        os.mkfifo(target)
    else:
        target.mkdir()
    status, _, err = walk(cli, "x.toml") if command == "walk" else cli("run", "x.toml")
    one_error(status, err, "x.toml", "not a regular file")


def test_every_scenario_reader_reads_at_most_the_limit(tmp_path, monkeypatch):
    # the limit is checked on what is read, not only on the size stat reports
    from uwrctl_pin import limits
    from uwrctl_pin.scenario.robot_walk import load_robot_scenario
    from uwrctl_pin.scenario.spec import load_scenario
    from uwrctl_pin.tune.gains import load_tuned

    big = tmp_path / "big.toml"
    big.write_text("# " + "x" * 2_000_000 + "\n")
    for load in (load_scenario, load_robot_scenario):
        with pytest.raises(ScenarioError, match="big.toml is 2000003 bytes, more than the "
                           "limit 1000000"):
            load(big)
    with pytest.raises(ParameterError, match="gains file .*big.toml is 2000003 bytes"):
        load_tuned(big)
    monkeypatch.setattr(limits, "MAX_SCENARIO_BYTES", 10)
    small = tmp_path / "small.toml"
    small.write_text("a = 1\n")
    assert limits.read_text_file(small, "scenario file") == "a = 1\n"
    small.write_text("a = 12345678\n")
    with pytest.raises(ParameterError, match="small.toml is 13 bytes"):
        limits.read_text_file(small, "scenario file")


@pytest.mark.parametrize("options, toml, culprits", [
    (("--duration", "1e308"), "", ("duration = 1e+308", "dt = 0.001", "limit")),
    ((), "duration = 1e300\ngrid = 1e-300\n", ("duration = 1e+300", "limit")),
    ((), "duration = 1e300\ndt = 1e-300\n", ("duration = 1e+300", "dt = 1e-300", "limit")),
    ((), "duration = 3000.0\ngrid = 1e-5\n", ("grid = 1e-05", "plan nodes", "limit")),
    ((), "grid = 0.0\n", ("grid must be > 0",)),
])
def test_an_absurd_walk_duration_is_refused_up_front(cli, tmp_path, options, toml, culprits):
    (tmp_path / "x.toml").write_text('name = "probe"\n' + toml)
    status, _, err = walk(cli, "x.toml", *options)
    one_error(status, err, *culprits)
    assert not (tmp_path / "out").exists()


def test_the_walk_plan_and_loop_bound_their_work_without_overflow():
    # the plan's node estimate ceil(1e300 / 1e-300) raised OverflowError
    from uwrctl_pin.effects.terrain import FlatTerrain
    from uwrctl_pin.locomotion.gait import RobotGait
    from uwrctl_pin.locomotion.plan import BodyCommand, plan_walk
    from uwrctl_pin.robot import crab_robot

    robot = crab_robot(geometry=False)
    with pytest.raises(ParameterError, match="IK solves, more than the limit"):
        plan_walk(robot, RobotGait(), BodyCommand(), FlatTerrain(), 1e300, grid=1e-300)


def test_a_robot_without_mass_is_refused_at_load(cli, tmp_path):
    # every link of mass 0: ZeroDivisionError in cost_of_transport after the walk
    from uwrctl_pin.robot.robot import load_robot

    text = bundled_robot_urdf("crab_robot").read_text(encoding="utf-8")
    import re

    zero = tmp_path / "zero_robot.urdf"
    zero.write_text(re.sub(r'<mass value="[^"]*"', '<mass value="0"', text))
    with pytest.raises(ParameterError, match="zero_robot.urdf: total mass 0 kg") as caught:
        load_robot(zero)
    assert isinstance(caught.value, UwrctlError) and isinstance(caught.value, ValueError)
    (tmp_path / "x.toml").write_text(f'name = "probe"\nrobot = "{zero}"\nduration = 2.0\n')
    status, _, err = walk(cli, "x.toml")
    one_error(status, err, "zero_robot.urdf", "total mass 0 kg")
    assert not (tmp_path / "out").exists()


# ------------------------------------------------------------------ 3. files and folders
def paper_toml(name: str) -> str:
    """The bundled paper-4.1 scenario with another ``name``."""
    from importlib import resources

    text = (resources.files("uwrctl_pin.scenario.bundled") / "paper-4.1.toml").read_text(
        encoding="utf-8")
    return text.replace('name = "paper-4.1"', f"name = {name!r}".replace("'", '"'), 1)


@pytest.mark.parametrize("name", ["../../evil", "/tmp/evil", "a\\nb", ".hidden", "a/b", "..",
                                  "x" * 101, ""])
@pytest.mark.parametrize("command", ["walk", "run"])
def test_a_scenario_name_that_is_no_folder_name_is_refused(cli, tmp_path, command, name):
    # without --out the name chose the path: ../../evil wrote outside results/
    toml = f'name = "{name}"\nduration = 2.0\n' if command == "walk" else paper_toml(name)
    (tmp_path / "x.toml").write_text(toml)
    args = ("walk", "x.toml", "--no-replay") if command == "walk" else ("run", "x.toml")
    status, _, err = cli(*args)
    one_error(status, err, "x.toml", "'name'", "names the output folder")
    assert sorted(os.listdir(tmp_path)) == ["x.toml"]


def test_a_folder_name_may_be_letters_digits_dashes_underscores_dots():
    from uwrctl_pin.scenario.robot_walk import parse_robot_scenario
    from uwrctl_pin.scenario.spec import parse_scenario

    assert parse_robot_scenario({"name": "Crab_2.walk-1"}).name == "Crab_2.walk-1"
    import tomllib

    assert parse_scenario(tomllib.loads(paper_toml("run_1.b-2"))).name == "run_1.b-2"


@pytest.mark.parametrize("command", ["walk", "run", "compare"])
def test_a_folder_with_a_manifest_and_the_users_files_is_never_replaced(cli, tmp_path,
                                                                         command):
    # the most serious defect: --out proj with a manifest.json deleted the user's files
    proj = tmp_path / "proj"
    proj.mkdir()
    (proj / "manifest.json").write_text('{"files": {"manifest": "manifest.json"}}')
    (proj / "table2.json").write_text("{}")
    (proj / "thesis.tex").write_text("mine")
    args = {"walk": ("walk", "crab-robot-walk", "--no-replay"),
            "run": ("run", "paper-4.1", "--no-figures"),
            "compare": ("compare", "paper-4.3", "--no-figures")}[command]
    status, out, err = cli(*args, "--out", "proj")
    one_error(status, err, "output folder proj", "'thesis.tex'", "did not write")
    assert out == "" and (proj / "thesis.tex").read_text() == "mine"
    assert sorted(os.listdir(tmp_path)) == ["proj"]  # no staging folder, nothing run


def test_only_a_folder_of_our_own_files_may_be_replaced(tmp_path):
    from uwrctl_pin.exceptions import InputError
    from uwrctl_pin.results.folders import check_output_folder, staged_folder

    run = tmp_path / "run"
    run.mkdir()
    for name in ("metrics.json", "trajectory.npz", "errors.png", "replay.html",
                 ".metrics.json.k2j4.json", "custom.png"):
        (run / name).write_text("")
    (run / "manifest.json").write_text('{"files": {"custom": "custom.png"}}')
    check_output_folder(run)  # listed in the manifest, or of the known set: ours
    compare = tmp_path / "compare"
    (compare / "asmc").mkdir(parents=True)
    (compare / "table2.json").write_text("{}")
    (compare / "asmc" / "metrics.json").write_text("{}")
    check_output_folder(compare, ("table2.json",))
    (compare / "asmc" / "draft.txt").write_text("mine")
    (run / "manifest.json").write_text('{"files": {}}')
    for folder, markers, foreign in ((run, ("manifest.json",), "custom.png"),
                                     (compare, ("table2.json",), "asmc/draft.txt")):
        with pytest.raises(InputError, match=f"holding '{foreign}', which uwrctl did not"):
            check_output_folder(folder, markers)
        with pytest.raises(InputError, match=foreign), staged_folder(folder, markers):
            pass
        assert (folder / foreign).exists()


@pytest.mark.parametrize("out, what", [(".", "the current folder"),
                                       ("..", "a parent of the current folder"),
                                       ("sub/..", "the current folder"),
                                       ("/", "the root folder"),
                                       ("~", "the home folder")])
@pytest.mark.parametrize("command", ["walk", "run"])
def test_out_that_is_or_holds_the_current_folder_is_refused_up_front(cli, tmp_path,
                                                                      monkeypatch, command,
                                                                      out, what):
    # --out . failed 'Device or resource busy' after the run and left a hidden ..x.old/
    work = tmp_path / "home" / "work"
    (work / "sub").mkdir(parents=True)
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    monkeypatch.chdir(work if out != "~" else tmp_path)
    out = str(tmp_path / "home") if out == "~" else out
    args = ("walk", "crab-robot-walk", "--no-replay") if command == "walk" else \
        ("run", "paper-4.1", "--no-figures")
    status, _, err = cli(*args, "--out", out)
    one_error(status, err, f"output folder {out} is {what}")
    assert sorted(os.listdir(work)) == ["sub"] and sorted(os.listdir(tmp_path)) == ["home"]


# ------------------------------------------------------------------ 2. interruptions
def hooked_env(tmp_path: Path, module: str, signum: int, thread: bool = False) -> dict:
    """An environment whose sitecustomize sends ``signum`` when ``module`` is imported.

    With ``thread`` it first starts a non-daemon thread that never ends (as a C extension's
    or a pool's thread still running when the interpreter would finalise).
    """
    site = tmp_path / "site"
    site.mkdir(exist_ok=True)
    (site / "sitecustomize.py").write_text(textwrap.dedent(f"""
        import os, sys, threading
        def hook(event, args):
            if event == "import" and args[0] == {module!r} and not hook.sent:
                hook.sent = True
                if {thread!r}:
                    threading.Thread(target=threading.Event().wait).start()
                os.kill(os.getpid(), {int(signum)})
        hook.sent = False
        sys.addaudithook(hook)
    """))
    return {**os.environ, "PYTHONPATH": os.pathsep.join([str(site), str(ROOT)])}


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
@pytest.mark.parametrize("module", ["uwrctl_pin.exceptions", "argparse"])
@pytest.mark.parametrize("entry", ["script", "-m"])
def test_a_signal_while_the_command_imports_the_package_is_one_line(tmp_path, entry, module,
                                                                    signum):
    # Ctrl-C in the first 30-55 ms (uwrctl_pin and uwrctl_pin.cli being imported, before
    # main) printed a KeyboardInterrupt traceback
    if entry == "script" and not SCRIPT.is_file():
        pytest.skip("no uwrctl console script beside this Python")
    command = [str(SCRIPT)] if entry == "script" else [sys.executable, "-m", "uwrctl_pin.cli"]
    run = subprocess.run([*command, "--version"], env=hooked_env(tmp_path, module, signum),
                         capture_output=True, text=True, timeout=HANG)
    assert (run.returncode, run.stderr, run.stdout) == (
        128 + signum, f"uwrctl: interrupted ({signal.Signals(signum).name})\n", "")


def test_a_program_importing_the_library_keeps_its_signal_handlers():
    code = "import signal, uwrctl_pin; print(signal.getsignal(signal.SIGINT).__name__)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env={**os.environ, "PYTHONPATH": str(ROOT)}, timeout=HANG)
    assert out.stdout.strip() == "default_int_handler", out.stderr


def test_an_interrupted_command_does_not_wait_for_running_threads(tmp_path):
    # SIGTERM in a walk once printed the line, then 'Fatal Python error: PyThreadState_Get
    # ... finalizing' (134): a thread still ran while the interpreter finalised. The
    # command now ends without finalising (os._exit after the line and every cleanup); a
    # thread that never ends would make the finalisation wait for ever.
    env = hooked_env(tmp_path, "numpy", signal.SIGTERM, thread=True)
    run = subprocess.run([sys.executable, "-m", "uwrctl_pin.cli", "info", "paper"], env=env,
                         capture_output=True, text=True, timeout=60)
    assert (run.returncode, run.stderr) == (143, "uwrctl: interrupted (SIGTERM)\n")


def test_a_signal_while_matplotlib_draws_is_one_line_and_no_file(cli, tmp_path, monkeypatch):
    # SIGTERM while drawing walk.png: matplotlib's C code made its own error of it (a
    # traceback, exit 1). Simulated: a savefig that turns an interrupt into a RuntimeError.
    from matplotlib.figure import Figure

    real = Figure.savefig

    def savefig(self, *args, **kwargs):
        try:
            os.kill(os.getpid(), signal.SIGTERM)
            for _ in range(100_000):  # else the handler runs on one of these bytecodes
                pass
        except KeyboardInterrupt:
            raise RuntimeError("Can not load face (FT2Font)") from None
        return real(self, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", savefig)
    status, _, err = cli("run", "paper-4.1", "--duration", "0.05", "--quiet", "--out", "r")
    assert (status, err) == (143, "uwrctl: interrupted (SIGTERM)\n")
    assert os.listdir(tmp_path) == []  # no run folder, no staging folder, no .png


# ------------------------------------------------------------------ 4. misleading messages
def test_a_negative_damping_ratio_is_named_with_its_value(cli, tmp_path):
    # said 'contact damping must be >= 0, got -12.37' (a derived value)
    from uwrctl_pin.effects.contact import contact_sized_for_load

    (tmp_path / "x.toml").write_text('name = "probe"\ndamping_ratio = -0.5\n')
    one_error(*walk(cli, "x.toml")[::2], "x.toml", "damping_ratio", "-0.5")
    with pytest.raises(ParameterError, match=r"contact damping_ratio must be >= 0, got -0\.5"):
        contact_sized_for_load(10.0, damping_ratio=-0.5)


def test_a_switch_target_that_is_no_boolean_says_true_or_false(cli, tmp_path):
    # said "cannot read 'no' as a number"
    (tmp_path / "x.toml").write_text('name = "probe"\n[targets]\nclearance = "no"\n')
    one_error(*walk(cli, "x.toml")[::2], "clearance", "true or false", "'no'")


def test_the_walk_summary_names_each_legs_law():
    # [controllers] L1 = "integral" printed "nonsingular on every leg"
    from uwrctl_pin.results.robot_walk import laws_summary
    from uwrctl_pin.scenario.robot_walk import parse_robot_scenario

    legs = ("L1", "L2", "R1")
    mixed = parse_robot_scenario({"controllers": {"L1": "integral"}})
    assert laws_summary(mixed, legs) == "integral on L1, nonsingular on L2, R1"
    assert laws_summary(parse_robot_scenario({}), legs) == "nonsingular on every leg"
    same = parse_robot_scenario({"controller": "asmc", "controllers": {"L1": "asmc"}})
    assert laws_summary(same, legs) == "asmc on every leg"


def test_an_existing_file_is_read_whatever_its_suffix_and_case(cli, tmp_path):
    # a file without a suffix said 'no robot scenario'; robot = "X.URDF" 'no bundled robot'
    from uwrctl_pin.cli.legs import _looks_like_path
    from uwrctl_pin.cli.robot_view import names_a_robot
    from uwrctl_pin.scenario.robot_walk import load_robot_scenario, scenario_robot

    (tmp_path / "walkfile").write_text('name = "plain"\nrobot = "NOPE.URDF"\n')
    scenario = load_robot_scenario(tmp_path / "walkfile")
    assert scenario.name == "plain"
    with pytest.raises(UwrctlError, match="NOPE.URDF") as caught:
        scenario_robot(scenario)
    assert "bundled" not in str(caught.value)
    assert _looks_like_path("LEG.URDF") and names_a_robot("my_robot.URDF")
    status, _, err = walk(cli, "missing")
    one_error(status, err, "no robot scenario 'missing': no such file")
