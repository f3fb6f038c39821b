"""No input crashes the process: the plugin's attributes, its plugin_state, plugin_data and the ctypes array API.

Every case runs in a subprocess (this file run as ``python test_plugin_safety.py --worker``, cases
as JSON on stdin, one result line per case), so that a crash is a test failure and not the end of
the test run; many cases share one subprocess, and a case that kills it is run again alone and
named in the failure. The fuzz tests draw their cases with hypothesis (fixed seeds: the same cases
on every run; ``TAILSITTER_FUZZ_BATCHES=k`` draws k + 1 times as many), the others are the reproducers of
issue 18 (each crashed the process before).

What a case must do besides not crashing:

- an attribute string the plugin refuses fails the compile with a message naming the instance;
  one it accepts compiles into a model that steps;
- a plugin_state block the plugin did not reset (zeros, garbage, a tag slot overwritten), output
  slots overwritten, or garbage in ``data.plugin_data`` fly exactly as after ``mj_resetData``;
- the ctypes functions either work or raise ``ValueError``/``TypeError``.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

WORKER = [sys.executable, str(Path(__file__).resolve()), "--worker"]
BATCHES = int(os.environ.get("TAILSITTER_FUZZ_BATCHES", "0"))


# --- the worker: runs cases in this process, one result line each --------------------------------------------------


def _models():
    import mujoco

    from tailsitter.envs.physics.airframes import CASAU
    from tailsitter.envs.physics.model import build_fleet_model, build_model

    return {"single": build_model(CASAU, 0.005), "fleet2": build_fleet_model([CASAU, CASAU], 0.005)}, mujoco


_START = {"single": ((0.0, 50.0, 0.3), (12.0, -1.0, 0.5), (6.0, 0.2))}
_START["fleet2"] = tuple(tuple(v) * 2 for v in _START["single"])


def _fly(mujoco, model, steps, block=None, writes=(), plugin_data=None):
    """qpos, qvel after ``steps`` from the standard start, with the plugin_state replaced/written first."""
    data = mujoco.MjData(model)
    qpos, qvel, inputs = _START["single" if model.nq == 3 else "fleet2"]
    data.qpos[:], data.qvel[:], data.userdata[:] = qpos, qvel, inputs
    if block is not None:
        data.plugin_state[:] = block
    for slot, value in writes:
        data.plugin_state[slot] = value
    if plugin_data is not None:
        data.plugin_data[:] = plugin_data
    mujoco.mj_step(model, data, steps)
    return data.qpos.copy(), data.qvel.copy()


def _case_attributes(case, cache):
    import mujoco

    from tailsitter.envs.physics.airframes import CASAU
    from tailsitter.envs.physics.model import build_spec

    spec = build_spec(CASAU, 0.005)
    config = dict(spec.plugins[0].config)
    for key in ("params", "userdata"):
        if case.get(key) is not None:
            config[key] = case[key]
        elif key in case:
            del config[key]
    spec.plugins[0].config = config
    try:
        model = spec.compile()
        data = mujoco.MjData(model)
    except Exception as error:  # noqa: BLE001 - the message is the result
        return {"refused": f"{type(error).__name__}: {error}"}
    data.qpos[:], data.qvel[:] = (0.0, 50.0, 0.3), (12.0, -1.0, 0.5)
    mujoco.mj_step(model, data, 5)
    return {"accepted": True, "finite": bool(np.isfinite(data.qpos).all())}


def _case_state(case, cache):
    if "models" not in cache:
        cache["models"] = _models()
    models, mujoco = cache["models"]
    model = models[case["model"]]
    key = ("reference", case["model"], case["steps"])
    if key not in cache:
        cache[key] = _fly(mujoco, model, case["steps"])
    qpos, qvel = _fly(mujoco, model, case["steps"], case.get("block"), case.get("writes", ()), case.get("plugin_data"))
    ref_qpos, ref_qvel = cache[key]
    return {"same": bool(np.array_equal(qpos, ref_qpos) and np.array_equal(qvel, ref_qvel))}


def _array(spec):
    """A test array from its JSON form: a list, or {"shape", "fill", "dtype"}."""
    if isinstance(spec, dict):
        return np.full(spec["shape"], spec["fill"], dtype=spec.get("dtype", "float64"))
    return np.asarray(spec, dtype=np.float64)


def _case_api(case, cache):
    from tailsitter.envs.physics import native_aero

    args = {k: (_array(v) if isinstance(v, (list, dict)) else v) for k, v in case["args"].items()}
    call = case["call"]
    try:
        if call == "raw_check_params":  # any count: the array has room for the most the C reads
            params = np.zeros(native_aero._layout("params_max"))
            err = native_aero._error_buffer()
            code = native_aero.LIBRARY.ts_check_params(params, args["nparams"], err, len(err))
            return {"ok": code == 0, "code": code}
        if call == "raw_counts":  # negative counts reach the C checks
            p = _casau().native_params()
            one = np.zeros((1, native_aero.STATE_SIZE))
            err = native_aero._error_buffer()
            lib, n = native_aero.LIBRARY, args["n"]
            codes = [
                lib.ts_refresh_outputs(p, p.size, n, one, np.zeros(3), np.zeros(3), np.zeros(1), err, len(err)),
                lib.ts_reset_states(n, one, None, err, len(err)),
                lib.ts_wrench_array(p, p.size, n, np.zeros(6), np.zeros(2), np.zeros(1), np.zeros(1), np.zeros(1),
                                    np.zeros(3),
                                    None, 0, None, err, len(err)),
                lib.ts_coefficients_array(1, np.zeros(8), n, np.zeros(1), np.zeros(1), np.zeros(1), err, len(err)),
                lib.ts_wind_array(one[0], n, np.zeros(1), np.zeros(2), err, len(err)),
            ]
            return {"ok": True, "codes": codes}
        function = {
            "refresh_outputs": native_aero.refresh_outputs,
            "reset_states": native_aero.reset_states,
            "wrench": native_aero.wrench,
            "state_derivative": native_aero.state_derivative,
            "coefficients": native_aero.coefficients,
            "wind_at": native_aero.wind_at,
            "gust_row": native_aero.gust_row,
        }[call]
        function(**args)
        return {"ok": True}
    except (ValueError, TypeError) as error:
        return {"error": f"{type(error).__name__}: {error}"}


def _worker() -> None:
    import tailsitter  # noqa: F401

    cases = json.loads(sys.stdin.read())
    cache: dict = {}
    run = {"attributes": _case_attributes, "state": _case_state, "api": _case_api}
    for i, case in enumerate(cases):
        print(f"START {i}", flush=True)
        try:
            result = run[case["kind"]](case, cache)
        except Exception as error:  # noqa: BLE001 - an unexpected exception is a result the test reports
            result = {"exception": f"{type(error).__name__}: {error}"}
        print(f"RESULT {i} {json.dumps(result)}", flush=True)


# --- the runner -------------------------------------------------------------------------------------------------------


def _death(code: int) -> str:
    return f"killed by {signal.Signals(-code).name}" if code < 0 else f"exit status {code}"


def run_cases(cases: list[dict], cwd: Path) -> list[dict]:
    """Results of ``cases`` run in one subprocess; a case that kills it fails the test, named and
    confirmed by running it alone."""
    done = subprocess.run(WORKER, input=json.dumps(cases), capture_output=True, text=True, cwd=cwd, timeout=600)
    results: dict[int, dict] = {}
    started = -1
    for line in done.stdout.splitlines():
        if line.startswith("START "):
            started = int(line.split()[1])
        elif line.startswith("RESULT "):
            _, i, payload = line.split(" ", 2)
            results[int(i)] = json.loads(payload)
    if done.returncode != 0 or len(results) != len(cases):
        culprit = cases[started] if 0 <= started < len(cases) else None
        alone = subprocess.run(WORKER, input=json.dumps([culprit]), capture_output=True, text=True, cwd=cwd,
                               timeout=600) if culprit is not None else None
        pytest.fail(
            f"the worker process died ({_death(done.returncode)}) in case {started} of {len(cases)}: "
            f"{json.dumps(culprit)[:2000]}; run alone: {_death(alone.returncode) if alone else 'n/a'}; "
            f"stderr: {done.stderr[-1500:]}"
        )
    unexpected = {i: r for i, r in results.items() if "exception" in r}
    assert not unexpected, {i: (cases[i], r) for i, r in list(unexpected.items())[:5]}
    return [results[i] for i in range(len(cases))]


# --- the reproducers of issue 18 ---------------------------------------------------------------------------------------


def _native():
    from tailsitter.envs.physics import native_aero

    return native_aero


def test_userdata_attributes_that_crashed_or_were_refused_are_refused_with_a_message(tmp_path):
    values = ["9223372036854775807", "-1", "1e30", "abc", str(2**31), "18446744073709551617", "9" * 400, "", " 0",
              "+0", "0x0", "1", "0 ", "\u00b2"]
    cases = [{"kind": "attributes", "userdata": v} for v in values + ["0", "0\u0000"]]
    results = run_cases(cases, tmp_path)
    for value, result in zip(values, results):
        assert "refused" in result, (value, result)
        assert "tailsitter.aero plugin instance 0: 'userdata' must be the index" in result["refused"], (value, result)
    # "0" and "0\0" (the plugin reads a C string: "0") are the one valid index with nuserdata = 2
    assert results[-2:] == [{"accepted": True, "finite": True}] * 2


def test_one_instance_on_two_bodies_is_refused(tmp_path):
    import mujoco

    from tailsitter.envs.physics.airframes import CASAU
    from tailsitter.envs.physics.model import build_spec

    spec = build_spec(CASAU, 0.005)
    spec.nuserdata = 4
    twin = spec.worldbody.add_body(name="twin", pos=[0, 5, 0])
    for name, jtype, axis in (("x2", mujoco.mjtJoint.mjJNT_SLIDE, [1, 0, 0]), ("z2", mujoco.mjtJoint.mjJNT_SLIDE,
                              [0, 0, 1]), ("p2", mujoco.mjtJoint.mjJNT_HINGE, [0, -1, 0])):
        twin.add_joint(name=name, type=jtype, axis=axis)
    twin.mass, twin.inertia, twin.explicitinertial = 1.0, [0.1, 0.1, 0.1], True
    twin.plugin = spec.body("aircraft").plugin
    with pytest.raises(ValueError, match="attached to 2 bodies; one instance flies one aircraft body"):
        spec.compile()


def test_garbage_zero_and_foreign_plugin_state_fly_as_after_a_reset(tmp_path):
    """1e9 in every slot (mj_step crashed), a FULLPHYSICS state built from zeros (flew another
    trajectory), NaN everywhere, an overwritten tag; in one aircraft and in a two-aircraft model."""
    native = _native()
    n = native.STATE_SIZE
    cases = []
    for model, blocks in (("single", 1), ("fleet2", 2)):
        for fill in (1e9, 0.0, float("nan"), -1e308, 2.0**31):
            cases.append({"kind": "state", "model": model, "steps": 40, "block": [fill] * (n * blocks)})
        cases.append({"kind": "state", "model": model, "steps": 40, "writes": [[native.Slots.TAG, 1.0]]})
    for case, result in zip(cases, run_cases(cases, tmp_path)):
        assert result["same"], case


def test_a_full_physics_state_from_zeros_flies_as_mj_get_state_after_a_reset():
    """The user's way in: mj_setState with a FULLPHYSICS vector of zeros but qpos, qvel (and time)."""
    import mujoco

    from tailsitter.envs.physics.airframes import CASAU
    from tailsitter.envs.physics.model import build_model

    model = build_model(CASAU, 0.005)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    reference = mujoco.MjData(model)
    reference.qpos[:], reference.qvel[:], reference.userdata[:] = (0.0, 50.0, 0.3), (12.0, -1.0, 0.5), (6.0, 0.2)
    state = np.zeros(mujoco.mj_stateSize(model, spec))
    state[1 : 1 + model.nq] = reference.qpos
    state[1 + model.nq : 1 + model.nq + model.nv] = reference.qvel
    data = mujoco.MjData(model)
    mujoco.mj_setState(model, data, state, spec)
    assert not data.plugin_state.any()  # the premise: the plugin's block is all zeros
    data.userdata[:] = reference.userdata
    mujoco.mj_step(model, reference, 200)
    mujoco.mj_step(model, data, 200)
    assert np.array_equal(data.qpos, reference.qpos) and np.array_equal(data.qvel, reference.qvel)


def test_rollout_initial_states_with_zero_or_garbage_plugin_state_on_two_threads():
    import mujoco
    import mujoco.rollout

    from tailsitter.envs.physics.airframes import CASAU
    from tailsitter.envs.physics.model import build_model

    model = build_model(CASAU, 0.005)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:] = (0.0, 50.0, 0.3), (12.0, -1.0, 0.5)
    good = np.empty(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, data, good, spec)
    rows = np.tile(good, (4, 1))
    plugin = slice(rows.shape[1] - model.npluginstate, rows.shape[1])
    rows[1, plugin], rows[2, plugin], rows[3, plugin] = 0.0, 1e9, np.nan
    controls = np.tile((6.0, 0.2), (4, 50, 1))
    states, _ = mujoco.rollout.rollout(model, [mujoco.MjData(model) for _ in range(2)], rows, controls,
                                       control_spec=mujoco.mjtState.mjSTATE_USERDATA)
    qpos_qvel = states[:, :, 1 : 1 + model.nq + model.nv]
    for i in (1, 2, 3):
        assert np.array_equal(qpos_qvel[i], qpos_qvel[0]), i


def test_a_block_from_another_model_flies_with_this_models_airframe():
    """plugin_state holds inputs only: a block from a pucci model, copied into a casau model's
    data, flies the casau airframe with the pucci block's wind (the same as writing that wind)."""
    import mujoco

    from tailsitter.envs.physics.airframes import CASAU, PUCCI
    from tailsitter.envs.physics.model import build_model

    native = _native()
    casau, pucci = build_model(CASAU, 0.005), build_model(PUCCI, 0.005)
    foreign = mujoco.MjData(pucci)
    foreign.plugin_state[native.Slots.WIND] = (3.0, -1.0)
    runs = []
    for block in (foreign.plugin_state, None):
        data = mujoco.MjData(casau)
        data.qpos[:], data.qvel[:], data.userdata[:] = (0.0, 50.0, 0.3), (12.0, -1.0, 0.5), (6.0, 0.2)
        if block is not None:
            data.plugin_state[:] = block
        else:
            data.plugin_state[native.Slots.WIND] = (3.0, -1.0)
        mujoco.mj_step(casau, data, 100)
        runs.append(np.concatenate([data.qpos, data.qvel]))
    assert np.array_equal(runs[0], runs[1])


def test_pickled_copied_and_garbage_plugin_data_fly_on_and_nothing_leaks():
    """plugin_data holds a handle, not a pointer: an unpickled MjData (which gets its original's
    handle) and one with garbage there re-derive their configuration from the model."""
    import copy
    import gc
    import pickle

    import mujoco

    from tailsitter.envs.physics.airframes import CASAU
    from tailsitter.envs.physics.model import build_model

    native = _native()
    gc.collect()
    before = native.live_configs()
    model = build_model(CASAU, 0.005)
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:], data.userdata[:] = (0.0, 50.0, 0.3), (12.0, -1.0, 0.5), (6.0, 0.2)
    assert native.live_configs() == before + 1
    reference = copy.copy(data)
    thawed = pickle.loads(pickle.dumps(data))
    assert thawed.plugin_data[0] == data.plugin_data[0]  # MuJoCo copies the field by value
    garbage = copy.deepcopy(data)
    garbage.plugin_data[:] = 0xDEADBEEFCAFE
    for d in (reference, thawed, garbage):
        mujoco.mj_step(d.model, d, 100)
    for d in (thawed, garbage):
        assert np.array_equal(d.qpos, reference.qpos) and np.array_equal(d.qvel, reference.qvel)
    del data, reference, thawed, garbage, model, d
    gc.collect()
    assert native.live_configs() == before


def test_refresh_outputs_refuses_a_block_that_was_not_reset(tmp_path):
    """It gave a bus error on a garbage block."""
    native = _native()
    n = native.STATE_SIZE
    params = _casau().native_params().tolist()
    cases = [{"kind": "api", "call": "refresh_outputs",
              "args": {"params": params, "plugin_state": {"shape": [2, n], "fill": fill}, "qpos": [[0, 0, 0]] * 2,
                       "qvel": [[0, 0, 0]] * 2, "thrust": [0, 0]}} for fill in (1e9, 0.0, float("nan"))]
    for result in run_cases(cases, tmp_path):
        assert "was not reset by the plugin" in result.get("error", ""), result


def _casau():
    from tailsitter.envs.physics.airframes import CASAU

    return CASAU


def test_the_library_loads_on_its_own(tmp_path):
    """ldd resolves libmujoco, and a fresh interpreter loads the library (which registers the plugin
    with MuJoCo) without importing mujoco first."""
    native = _native()
    script = ("import ctypes, sys; lib = ctypes.CDLL(sys.argv[1]); assert 'mujoco' not in sys.modules; "
              "print(lib.ts_mujoco_header_version())")
    done = subprocess.run([sys.executable, "-c", script, native.LIBRARY_PATH], capture_output=True, text=True,
                          cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    import mujoco

    assert int(done.stdout) == mujoco.mj_version()
    ldd = subprocess.run(["ldd", native.LIBRARY_PATH], capture_output=True, text=True)
    line = next(l for l in ldd.stdout.splitlines() if "libmujoco" in l)
    assert "not found" not in line and "=> /" in line, line


# --- fuzz ---------------------------------------------------------------------------------------------------------------

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, Phase, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

def draw_cases(strategy, count: int) -> list:
    """``count`` examples of ``strategy`` as hypothesis generates them (extremes included), the same
    on every run; they are then run as one batch. No shrinking: the runner names a crashing case by
    running it alone."""
    cases: list = []

    @settings(max_examples=count, derandomize=True, database=None, deadline=None, phases=[Phase.generate],
              suppress_health_check=list(HealthCheck))
    @given(strategy)
    def collect(case):
        cases.append(case)

    collect()
    return cases

_extreme = st.sampled_from([0.0, -0.0, 1.0, -1.0, 1e9, -1e9, 2.0**31, 2.0**63, 1e308, -1e308, 5e-324,
                            float("inf"), float("-inf"), float("nan")])
_numbers = st.one_of(st.floats(allow_nan=True, allow_infinity=True), _extreme,
                     st.integers(-(2**70), 2**70).map(float))
_text = st.text(st.characters(exclude_categories=("Cs",)), max_size=40)
_integer_text = st.one_of(st.integers(-(2**80), 2**80).map(str), st.integers(0, 3).map(str))
_number_text = st.one_of(_numbers.map(repr), _numbers.map(lambda v: f"{v:.17g}"), _integer_text, _text,
                         st.sampled_from(["nan", "inf", "-inf", "0x1p3", "1e999", "1,5", "--1", "1e", ".", ""]))


def _params_text(tokens):
    return " ".join(tokens)


@st.composite
def _params_strings(draw):
    """The casau parameter array as text with tokens replaced, dropped, repeated or appended, or any text."""
    from tailsitter.envs.physics import native_aero

    tokens = native_aero.params_text(_casau().native_params()).split()
    how = draw(st.sampled_from(["replace", "replace", "drop", "append", "repeat", "text", "spaces"]))
    if how == "replace":
        for _ in range(draw(st.integers(1, 3))):
            tokens[draw(st.integers(0, len(tokens) - 1))] = draw(_number_text)
    elif how == "drop":
        del tokens[draw(st.integers(0, len(tokens) - 1)):]
    elif how == "append":
        tokens += draw(st.lists(_number_text, min_size=1, max_size=60))
    elif how == "repeat":
        tokens = tokens * draw(st.integers(2, 4))
    elif how == "text":
        return draw(_text)
    else:
        return draw(st.sampled_from(["\t", "\n", "\r\n"])).join(tokens)
    return _params_text(tokens)


_attribute_case = st.builds(
    lambda params, userdata: {"kind": "attributes", "params": params, "userdata": userdata},
    st.one_of(st.none(), _params_strings()),
    st.one_of(st.none(), _number_text, _integer_text),
)


def _userdata_is_valid(text: str | None) -> bool:
    """What the plugin accepts for the template's nuserdata = 2: digits only (up to a NUL, where the
    C string ends), at most 0."""
    digits = None if text is None else text.split("\x00")[0]
    return bool(digits) and set(digits) <= set("0123456789") and int(digits) == 0


def test_fuzz_attribute_strings(tmp_path):
    cases = draw_cases(_attribute_case, 250 * (1 + BATCHES))
    # and with a valid userdata, where params alone decide
    cases += draw_cases(_params_strings().map(lambda p: {"kind": "attributes", "params": p, "userdata": "0"}),
                        50 * (1 + BATCHES))
    results = run_cases(cases, tmp_path)
    print(f"{len(cases)} attribute cases: {sum('refused' in r for r in results)} refused with a message, "
          f"{sum('accepted' in r for r in results)} accepted and flown")
    for case, result in zip(cases, results):
        if "refused" in result:
            assert "tailsitter.aero plugin instance 0:" in result["refused"], (case, result)
            if "'userdata' must be" in result["refused"]:
                assert not _userdata_is_valid(case.get("userdata")), (case, result)
        else:  # accepted and stepped (a finite parameter may still make the flight diverge)
            assert result["accepted"], (case, result)
            assert _userdata_is_valid(case.get("userdata")), (case, result)
    assert any("refused" in r for r in results) and any("accepted" in r for r in results)


@st.composite
def _state_case(draw):
    from tailsitter.envs.physics import native_aero

    model = draw(st.sampled_from(["single", "fleet2"]))
    blocks = 1 if model == "single" else 2
    n = native_aero.STATE_SIZE * blocks
    outputs = [s for s in range(n) if s % native_aero.STATE_SIZE >= native_aero.Slots.CONTACT_SPEED]
    how = draw(st.sampled_from(["block", "outputs", "tag", "inputs", "plugin_data"]))
    case = {"kind": "state", "model": model, "steps": draw(st.integers(1, 30)), "how": how}
    if how == "block":  # the whole state, not reset by the plugin
        block = draw(st.lists(_numbers, min_size=n, max_size=n))
        for b in range(blocks):
            if block[b * native_aero.STATE_SIZE] == native_aero.STATE_TAG:
                block[b * native_aero.STATE_SIZE] = 0.0
        case["block"] = block
    elif how == "outputs":
        case["writes"] = draw(st.lists(st.tuples(st.sampled_from(outputs), _numbers), min_size=1, max_size=12))
    elif how == "tag":
        tags = [b * native_aero.STATE_SIZE for b in range(blocks)]
        value = draw(_numbers.filter(lambda v: v != native_aero.STATE_TAG))
        case["writes"] = [(t, value) for t in tags] + draw(
            st.lists(st.tuples(st.integers(0, n - 1).filter(lambda s: s not in tags), _numbers), max_size=12))
    elif how == "inputs":  # the user's own inputs: anything, as long as nothing crashes
        case["writes"] = draw(st.lists(st.tuples(st.integers(0, n - 1), _numbers), min_size=1, max_size=12))
    else:
        case["plugin_data"] = draw(st.lists(st.integers(0, 2**64 - 1), min_size=blocks, max_size=blocks))
    return case


def test_fuzz_plugin_state_and_plugin_data(tmp_path):
    cases = draw_cases(_state_case(), 300 * (1 + BATCHES))
    results = run_cases(cases, tmp_path)
    for case, result in zip(cases, results):
        if case["how"] != "inputs":
            assert result["same"], case
    kinds = {how: sum(c["how"] == how for c in cases) for how in ("block", "outputs", "tag", "inputs", "plugin_data")}
    print(f"{len(cases)} plugin_state/plugin_data cases, none crashed; by kind: {kinds}")


def _array_spec(width=None):
    shapes = st.one_of(st.just([width] if width else [3]), st.lists(st.integers(0, 4), max_size=3))
    return st.one_of(
        st.builds(lambda shape, fill: {"shape": shape, "fill": fill}, shapes, _numbers),
        st.lists(_numbers, max_size=8),
    )


@st.composite
def _api_case(draw):
    from tailsitter.envs.physics import native_aero

    good = _casau().native_params().tolist()
    params = draw(st.one_of(st.just(good), st.lists(_numbers, max_size=70),
                            st.builds(lambda i, v: good[:i] + [v] + good[i + 1:], st.integers(0, len(good) - 1),
                                      _numbers)))
    n = native_aero.STATE_SIZE
    block = draw(st.one_of(
        st.builds(lambda k, fill: {"shape": [k, n], "fill": fill}, st.integers(0, 3), _numbers),
        st.builds(lambda writes: [[native_aero.STATE_TAG] + [0.0] * (n - 1)] if not writes else
                  [[native_aero.STATE_TAG if s == 0 else dict(writes).get(s, 0.0) for s in range(n)]],
                  st.lists(st.tuples(st.integers(1, n - 1), _numbers), max_size=6)),
        _array_spec()))
    call = draw(st.sampled_from(["refresh_outputs", "reset_states", "wrench", "state_derivative", "coefficients",
                                 "wind_at", "gust_row", "raw_check_params", "raw_counts"]))
    rows = draw(st.integers(0, 3))
    states = draw(st.one_of(st.builds(lambda fill: {"shape": [rows, 6], "fill": fill}, _numbers), _array_spec(6)))
    args = {
        "refresh_outputs": lambda: {"params": params, "plugin_state": block, "qpos": draw(_array_spec(3)),
                                    "qvel": draw(_array_spec(3)), "thrust": draw(_array_spec())},
        "reset_states": lambda: {"plugin_state": block, "step_start": draw(st.one_of(st.none(), _array_spec()))},
        "wrench": lambda: {"params": params, "states": states, "wind": draw(_array_spec(2)),
                           "thrust": draw(_numbers), "surfaces": draw(st.booleans())},
        "state_derivative": lambda: {"params": params, "mass": draw(_numbers), "inertia_yy": draw(_numbers),
                                     "gravity": draw(_numbers), "states": states, "thrust": draw(_numbers),
                                     "torque": draw(_numbers)},
        "coefficients": lambda: {"kind": draw(st.integers(-(2**31), 2**31 - 1)),
                                 "model_params": draw(st.lists(_numbers, max_size=10)),
                                 "alpha": draw(_array_spec())},
        "wind_at": lambda: {"plugin_state": draw(st.one_of(st.just(block), st.lists(_numbers, min_size=n,
                                                                                       max_size=n))),
                            "times": draw(_array_spec())},
        "gust_row": lambda: {"amplitude": draw(_numbers), "direction": [draw(_numbers), draw(_numbers)],
                             "start": draw(_numbers), "duration": draw(_numbers)},
        "raw_check_params": lambda: {"nparams": draw(st.integers(-(2**31), 2**31 - 1))},
        "raw_counts": lambda: {"n": draw(st.integers(-(2**63), -1))},
    }[call]()
    if call == "wind_at" and isinstance(args["plugin_state"], dict) and args["plugin_state"]["shape"][:1] == [1]:
        args["plugin_state"]["shape"] = [n]
    return {"kind": "api", "call": call, "args": args}


def test_fuzz_ctypes_array_api(tmp_path):
    cases = draw_cases(_api_case(), 300 * (1 + BATCHES))
    results = run_cases(cases, tmp_path)
    print(f"{len(cases)} ctypes cases: {sum('ok' in r for r in results)} ran, "
          f"{sum('error' in r for r in results)} refused with ValueError/TypeError, none crashed")
    for case, result in zip(cases, results):
        if case["call"] == "raw_counts":
            assert result["codes"] == [-1] * 5, (case, result)  # every negative count is refused
        elif case["call"] == "raw_check_params":  # zeros are no parameter array, whatever the count
            assert result["code"] == -1, (case, result)
    assert any("ok" in r for r in results) and any("error" in r for r in results)


if __name__ == "__main__" and sys.argv[1:] == ["--worker"]:
    _worker()
