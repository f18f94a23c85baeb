"""Fuzz test: malformed inputs fed to the CLI end with exit code 2 and one message line
naming the file and the key or value, no traceback, nothing written, nothing that existed
before changed; damaged run directories end with exit 0, 2 or 4, never a traceback, and an
exit 2 is one line.

Each target in FUZZ_TARGETS is (name, strategy of (file bytes, words the message must
contain), command for (input path, output path)). Config targets mutate one key of a valid
config of each kind (the disk run's, a sweep file's base, the wheelset's for every `wheelset`
command, the vehicle's for every `vehicle` command, profile wear's on the wheelset and the
vehicle, the measured-profile config's, calibrate's, the cosim driver's disk config): a wrong
type, a value out of its documented range, inf/nan, an unknown key or section, or the bytes of
the file (BOM, NUL, invalid UTF-8, broken TOML). The keys come from the config classes, so a
new key is fuzzed without editing this file. `--set SECTION.KEY=VALUE` overrides of the
wheelset and vehicle commands get the same wrong values (OVERRIDE_TARGETS); profile files
(`geometry`, `conicity`, `geometry-figures`) damaged valid profiles (PROFILE_TARGETS);
calibrate's measurements damaged CSV rows; the commands that read a finished run (`plot`,
`profile-wear-plot`, `profile-wear-export`, `compare`, `run --resume`, `profile-wear --resume`)
a copy of one whose results.nc, summary.json or run.json is deleted, emptied, cut, garbage or
the other kind's (RUN_TARGETS); every numeric option of every command that takes one gets
non-numbers and non-finite numbers (OPTION_TARGETS). `test_every_command_is_fuzzed` fails
when a command of `railwear --help` has no target.

Examples: bounded by the hypothesis profile (conftest: 40 per target in the default suite,
600 under `make test-slow`, which sets HYPOTHESIS_PROFILE=railwear-slow); a target with fewer
distinct inputs (the run damages, the option values) stops when hypothesis has tried them all.
"""

from __future__ import annotations

import json
import math
import shutil
import tempfile
import tomllib
import typing
from pathlib import Path

import annotated_types
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from railwear.cli import app
from railwear.profile_wear.config import ProfileWearConfig, VehicleProfileWearConfig
from railwear.io.config import RunConfig
from railwear.polygon.config import PolygonConfig
from railwear.vehicle.config import VehicleRunConfig
from railwear.wheelset.config import WheelsetRunConfig

from .conftest import TINY, tree_digest

ROOT = Path(__file__).resolve().parents[3]
TEXTBOOK = ROOT / "configs" / "wheelset_textbook.toml"
VEHICLE_TEXTBOOK = ROOT / "configs" / "vehicle_textbook.toml"
PROFILE_WEAR = ROOT / "configs" / "profile_wear_wheelset.toml"
VEHICLE_PROFILE_WEAR = ROOT / "configs" / "profile_wear.toml"
MALFORMED = ROOT / "tests" / "data" / "malformed"
WORN = ROOT / "tests" / "data" / "profiles" / "worn_high_mileage.prw"

# ---------------------------------------------------------------------------------------
# What a config may hold


def _section_classes(config_class) -> dict:
    """Section name -> section class of a whole-run config class (its fields that are models)."""
    classes = {}
    for section, field in config_class.model_fields.items():
        for cls in (field.annotation, *typing.get_args(field.annotation)):
            if hasattr(cls, "model_fields"):
                classes[section] = cls
                break
    return classes


def _fields(sections: dict) -> list:
    """(section, key, FieldInfo) of every key a user sets (not the model name, not a list of tables)."""
    return [(section, key, info) for section, cls in sections.items() for key, info in cls.model_fields.items()
            if key != "name" and not (typing.get_origin(info.annotation) is list)]


SECTIONS = _section_classes(RunConfig)
FIELDS = _fields(SECTIONS)
WHEELSET_SECTIONS = _section_classes(WheelsetRunConfig)
WHEELSET_FIELDS = _fields(WHEELSET_SECTIONS)
VEHICLE_SECTIONS = _section_classes(VehicleRunConfig)
VEHICLE_FIELDS = _fields(VEHICLE_SECTIONS)
PROFILE_WEAR_SECTIONS = _section_classes(ProfileWearConfig)
PROFILE_WEAR_FIELDS = _fields(PROFILE_WEAR_SECTIONS)
VEHICLE_PROFILE_WEAR_SECTIONS = _section_classes(VehicleProfileWearConfig)
VEHICLE_PROFILE_WEAR_FIELDS = _fields(VEHICLE_PROFILE_WEAR_SECTIONS)
POLYGON_SECTIONS = _section_classes(PolygonConfig)
POLYGON_FIELDS = _fields(POLYGON_SECTIONS)


def _kind(info) -> str:
    annotation = info.annotation
    args = [a for a in typing.get_args(annotation) if a is not type(None)]
    if len(args) == 1 and typing.get_origin(annotation) is not typing.Literal:  # X | None: a value of X
        annotation = args[0]
    if typing.get_origin(annotation) is typing.Literal:
        return "literal"
    return {bool: "bool", int: "int", float: "float", str: "str"}.get(annotation, "other")


def _allowed(info) -> set:
    annotation = info.annotation
    for a in (annotation, *typing.get_args(annotation)):
        if typing.get_origin(a) is typing.Literal:
            return set(typing.get_args(a))
    return set()


def _toml(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        # A TOML basic string: JSON's escapes, but astral characters raw (TOML has no surrogate
        # pairs) and DEL escaped (TOML forbids it raw).
        return json.dumps(value, ensure_ascii=False).replace("\x7f", "\\u007f")
    if isinstance(value, list):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {_toml(v)}" for k, v in value.items()) + "}"
    raise TypeError(value)


def _wrong_type(info) -> st.SearchStrategy:
    kind = _kind(info)
    text = st.text(min_size=0, max_size=8)
    others = st.one_of(st.lists(st.integers(-5, 5), max_size=2), st.just({"a": 1}))
    if kind == "float":
        # a number as a string ("44") is a wrong type too: strict values
        return st.one_of(text, st.floats(-1e3, 1e3).map(repr), st.booleans(), others)
    if kind == "int":
        return st.one_of(text, st.integers(-100, 100).map(str), st.booleans(), others,
                         st.floats(allow_nan=False, allow_infinity=False).filter(lambda v: v != int(v)))
    if kind == "bool":
        return st.one_of(text, st.integers(), st.floats(allow_nan=False), others)
    if kind == "literal":
        allowed = _allowed(info)
        return st.one_of(text.filter(lambda v: v not in allowed), st.integers(), st.booleans(), others)
    if kind == "str":
        return st.one_of(st.integers(), st.booleans(), st.lists(st.integers(-5, 5), max_size=2))
    # a list field (per-wheelset torques, cases, ...): a number, or a list of tables; a list of
    # numbers could be right (two torques for the two wheelsets of one bogie are)
    return st.one_of(st.integers(), st.lists(st.just({"a": 1}), min_size=1, max_size=2))


def _out_of_range(info) -> st.SearchStrategy | None:
    """Values outside the field's documented bounds (Field gt/ge/lt/le), and inf/nan for floats."""
    kind = _kind(info)
    if kind not in ("float", "int"):
        return None
    options = []
    finite = dict(allow_nan=False, allow_infinity=False)
    for bound in info.metadata:
        if isinstance(bound, annotated_types.Gt):
            options.append(st.floats(max_value=bound.gt, **finite) if kind == "float"
                           else st.integers(max_value=math.floor(bound.gt)))
        elif isinstance(bound, annotated_types.Ge):
            options.append(st.floats(max_value=bound.ge, exclude_max=True, **finite) if kind == "float"
                           else st.integers(max_value=math.ceil(bound.ge) - 1))
        elif isinstance(bound, annotated_types.Lt):
            options.append(st.floats(min_value=bound.lt, **finite) if kind == "float"
                           else st.integers(min_value=math.ceil(bound.lt)))
        elif isinstance(bound, annotated_types.Le):
            options.append(st.floats(min_value=bound.le, exclude_min=True, **finite) if kind == "float"
                           else st.integers(min_value=math.floor(bound.le) + 1))
    if kind == "float":
        options.append(st.sampled_from([math.inf, -math.inf, math.nan]))
    return st.one_of(options) if options else None


IDENT = st.from_regex(r"[a-z][a-z_]{0,12}", fullmatch=True)


def _mutation(draw, sections: dict, fields: list, classes: dict) -> list[str]:
    """Put one mistake into ``sections`` (section -> key -> value); the words its message must hold."""
    how = draw(st.sampled_from(["type", "range", "unknown_key", "unknown_section"]))
    if how in ("type", "range"):
        candidates = fields if how == "type" else [f for f in fields if _out_of_range(f[2]) is not None]
        section, key, info = draw(st.sampled_from(candidates))
        value = draw(_wrong_type(info) if how == "type" else _out_of_range(info))
        sections.setdefault(section, {})[key] = value
        return [f"{section}.{key}"]
    if how == "unknown_key":
        section = draw(st.sampled_from(sorted(classes)))
        key = draw(IDENT.filter(lambda k: k not in classes[section].model_fields))
        sections.setdefault(section, {})[key] = draw(st.integers(0, 9))
        return [f"{section}.{key}", "unknown key"]
    section = draw(IDENT.filter(lambda k: k not in classes and k != "base_directory"))
    sections[section] = {"x": 1}
    return [section, "unknown key"]


def _damaged(draw, data: bytes) -> bytes:
    damage = draw(st.sampled_from(["bom", "nul", "latin1", "unclosed", "no_equals"]))
    at = draw(st.integers(0, len(data)))
    return {"bom": b"\xef\xbb\xbf" + data,
            "nul": data[:at] + b"\x00" + data[at:],
            "latin1": data[:at] + b"# caf\xe9\n" + data[at:],
            "unclosed": data + b"[outer\n",
            "no_equals": data + b"stray words\n"}[damage]


def _text(sections: dict) -> str:
    return "".join(f"[{s}]\n" + "".join(f"{k} = {_toml(v)}\n" for k, v in values.items())
                   for s, values in sections.items())


def config_strategy(base, fields: list, classes: dict):
    """(TOML bytes, words) of the config ``base()`` (section -> key -> value) with one mistake,
    or its bytes damaged (one time in five)."""

    @st.composite
    def strategy(draw):
        sections = base()
        if draw(st.integers(0, 4)) == 0:
            return _damaged(draw, _text(sections).encode()), []
        words = _mutation(draw, sections, fields, classes)
        return _text(sections).encode(), words

    return strategy()


def _disk_base() -> dict:
    return {"surface": {"nodes": 64}, "collection": {"first_warmup": 1.0}, "outer": {"final_time": 0.05}}


def bad_config():
    """(TOML bytes, words the error line must contain) of a run config with one mistake."""
    return config_strategy(_disk_base, FIELDS, SECTIONS)


def bad_wheelset_config():
    return config_strategy(lambda: tomllib.loads(TEXTBOOK.read_text()), WHEELSET_FIELDS, WHEELSET_SECTIONS)


def bad_vehicle_config():
    return config_strategy(lambda: tomllib.loads(VEHICLE_TEXTBOOK.read_text()), VEHICLE_FIELDS, VEHICLE_SECTIONS)


def bad_profile_wear_config():
    return config_strategy(lambda: _one_step(tomllib.loads(PROFILE_WEAR.read_text())), PROFILE_WEAR_FIELDS,
                           PROFILE_WEAR_SECTIONS)


def _one_step(data: dict) -> dict:
    """A profile-wear example cut to one outer step: a mutation that slips through as valid
    then fails its exit-2 check in seconds, not after the example's 2,000 km."""
    data.setdefault("outer", {})["max_steps"] = 1
    return data


def bad_vehicle_profile_wear_config():
    return config_strategy(lambda: _one_step(tomllib.loads(VEHICLE_PROFILE_WEAR.read_text())),
                           VEHICLE_PROFILE_WEAR_FIELDS, VEHICLE_PROFILE_WEAR_SECTIONS)


MEASURED = ROOT / "configs" / "profile_wear_measured.toml"


def _measured_base() -> dict:
    """The measured-profile example with its file paths absolute (the fuzzed copy lives elsewhere)."""
    data = tomllib.loads(MEASURED.read_text())

    def absolute(table: dict) -> None:
        for key, value in table.items():
            if key.endswith("_file") or key.endswith("_file_right"):
                table[key] = str((MEASURED.parent / value).resolve())

    absolute(data["profiles"])
    for entry in data.get("wheelset_profiles", []):
        absolute(entry)
    return data


def _text_with_lists(sections: dict) -> str:
    """TOML of ``sections`` where a list of tables ([[wheelset_profiles]]) is written as such."""
    tables = {k: v for k, v in sections.items() if not isinstance(v, list)}
    arrays = {k: v for k, v in sections.items() if isinstance(v, list)}
    return _text(tables) + "".join(f"[[{name}]]\n" + "".join(f"{k} = {_toml(v)}\n" for k, v in entry.items())
                                   for name, entries in arrays.items() for entry in entries)


def bad_measured_config():
    """The measured-profile config (vehicle, [profiles] kind = "files", [[wheelset_profiles]]) with one mistake."""
    sections = _section_classes(VehicleProfileWearConfig)
    fields = _fields(sections)

    @st.composite
    def strategy(draw):
        data = _measured_base()
        if draw(st.integers(0, 4)) == 0:
            return _damaged(draw, _text_with_lists(data).encode()), []
        words = _mutation(draw, data, fields, sections)
        return _text_with_lists(data).encode(), words

    return strategy()


@st.composite
def bad_sweep(draw):
    """A sweep file whose base config has one mistake (the message names the sweep file)."""
    data, words = draw(bad_config())
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        return data, words  # byte damage: the sweep file itself is unreadable
    if text.startswith("\ufeff") or "\x00" in text:
        return data, words
    return text.replace("\n[", "\n[base.").replace("[", "[base.", 1) if text.startswith("[") else text, words


def _run(path: Path, out: Path) -> list[str]:
    return ["run", str(path), "--out", str(out), "--quiet"]


def _sweep(path: Path, out: Path) -> list[str]:
    return ["sweep", str(path), "--out", str(out), "--workers", "0", "--quiet"]


def _cosim_driver(path: Path, out: Path) -> list[str]:
    return ["cosim", "driver", str(path), "--exchange", str(out.parent / "exchange"), "--out", str(out), "--quiet"]


def _wheelset(command: str, *extra: str):
    def args(path: Path, out: Path) -> list[str]:
        return ["wheelset", command, str(path), *extra, "--out", str(out)]

    return args


def _vehicle(command: str, *extra: str):
    def args(path: Path, out: Path) -> list[str]:
        return ["vehicle", command, str(path), *extra, "--out", str(out)]

    return args


def _profile_wear(path: Path, out: Path) -> list[str]:
    return ["profile-wear", str(path), "--out", str(out), "--workers", "0"]


MEASUREMENTS = "wheelset,side,mileage_km,flange_thickness_mm,qr_mm\n1,left,20000,32.3,10.6\n1,right,20000,32.3,10.6\n"


def _calibrate(path: Path, out: Path) -> list[str]:
    measurements = path.parent / "measured.csv"
    measurements.write_text(MEASUREMENTS)
    return ["calibrate", str(path), "--measurements", str(measurements), "--out", str(out), "--workers", "0",
            "--no-figures"]


POLYGON = ROOT / "configs" / "polygon_metro.toml"


def bad_polygon_config():
    """The metro polygon example (its sections; the top-level name keeps its default) with one mistake."""
    return config_strategy(lambda: {k: v for k, v in tomllib.loads(POLYGON.read_text()).items() if isinstance(v, dict)},
                           POLYGON_FIELDS, POLYGON_SECTIONS)


def _polygon_spectrum(path: Path, out: Path) -> list[str]:
    return ["polygon", "spectrum", str(path), "--speeds", "19.4", "--out", str(out), "--workers", "0", "--no-figures"]


def _polygon_run(path: Path, out: Path) -> list[str]:
    return ["polygon", "run", str(path), "--out", str(out)]


FUZZ_TARGETS = [
    ("run-config", bad_config(), _run),
    ("sweep-file", bad_sweep(), _sweep),
    ("cosim-driver-config", bad_config(), _cosim_driver),
    ("wheelset-simulate-config", bad_wheelset_config(), _wheelset("simulate", "--no-figures")),
    ("wheelset-stability-config", bad_wheelset_config(), _wheelset("stability", "--no-progress")),
    ("wheelset-bifurcation-config", bad_wheelset_config(),
     _wheelset("bifurcation", "--speeds", "50", "--workers", "0", "--no-progress")),
    ("wheelset-curving-config", bad_wheelset_config(), _wheelset("curving", "--no-progress")),
    ("vehicle-simulate-config", bad_vehicle_config(), _vehicle("simulate", "--no-figures")),
    ("vehicle-stability-config", bad_vehicle_config(), _vehicle("stability", "--speeds", "30", "--no-progress")),
    ("vehicle-bifurcation-config", bad_vehicle_config(),
     _vehicle("bifurcation", "--speeds", "30", "--workers", "0", "--no-progress")),
    ("vehicle-curving-config", bad_vehicle_config(), _vehicle("curving", "--radius", "1000", "--no-progress")),
    ("profile-wear-config", bad_profile_wear_config(), _profile_wear),
    ("profile-wear-vehicle-config", bad_vehicle_profile_wear_config(), _profile_wear),
    ("profile-wear-measured-config", bad_measured_config(), _profile_wear),
    ("calibrate-config", bad_profile_wear_config(), _calibrate),
    ("polygon-spectrum-config", bad_polygon_config(), _polygon_spectrum),
    ("polygon-run-config", bad_polygon_config(), _polygon_run),
]


def _scratch():
    """A scratch directory with an earlier run's file and a good config in it (to prove that
    nothing was written and nothing changed)."""
    scratch = tempfile.TemporaryDirectory()
    root = Path(scratch.name)
    (root / "earlier").mkdir()
    (root / "earlier" / "results.nc").write_bytes(b"an earlier run's file")
    (root / "good.toml").write_text(TINY)
    return scratch, root


def _one_line_exit_2(result, detail: str) -> str:
    assert result.exit_code == 2, detail
    assert result.exception is None or isinstance(result.exception, SystemExit), detail
    assert "Traceback" not in result.output, detail
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, detail
    return lines[0]


def _names(word: str, line: str) -> bool:
    """``line`` holds ``word``; a key SECTION.KEY may also be named as '[SECTION] KEY'."""
    section, dot, key = word.partition(".")
    return word in line or (bool(dot) and f"[{section}] {key}" in line)


def _check(data: bytes, words: list[str], command, suffix: str = ".toml") -> None:
    scratch, root = _scratch()
    with scratch:
        path = root / f"input{suffix}"
        path.write_bytes(data if isinstance(data, bytes) else data.encode())
        out = root / "out"
        args = command(path, out)  # may write its own good inputs next to the fuzzed one
        before = tree_digest(root)
        result = CliRunner().invoke(app, args)
        detail = f"input {data!r}\noutput {result.output}"
        line = _one_line_exit_2(result, detail)
        assert str(path) in line and all(_names(w, line) for w in words), detail
        assert not out.exists(), detail
        assert tree_digest(root) == before, detail  # nothing written, nothing changed


@pytest.mark.parametrize("name, strategy, command", FUZZ_TARGETS, ids=[t[0] for t in FUZZ_TARGETS])
def test_malformed_input_is_one_line_exit_2_and_nothing_written(name, strategy, command):
    @settings(suppress_health_check=[HealthCheck.too_slow])
    @given(strategy)
    def check(case):
        data, words = case
        _check(data, words, command)

    check()


# ---------------------------------------------------------------------------------------
# --set overrides of the wheelset commands


@st.composite
def bad_override(draw, fields=WHEELSET_FIELDS):
    """(the --set item, words) with a wrong type or a value out of range for one key of ``fields``."""
    how = draw(st.sampled_from(["type", "range"]))
    candidates = fields if how == "type" else [f for f in fields if _out_of_range(f[2]) is not None]
    section, key, info = draw(st.sampled_from(candidates))
    value = draw(_wrong_type(info) if how == "type" else _out_of_range(info))
    return f"{section}.{key}={_toml(value)}", [f"{section}.{key}"]


OVERRIDE_TARGETS = [  # (group, command, its config, fields, options after the config)
    ("wheelset", "simulate", TEXTBOOK, WHEELSET_FIELDS, ["--no-figures"]),
    ("wheelset", "stability", TEXTBOOK, WHEELSET_FIELDS, ["--no-progress"]),
    ("wheelset", "bifurcation", TEXTBOOK, WHEELSET_FIELDS, ["--speeds", "50", "--workers", "0", "--no-progress"]),
    ("wheelset", "curving", TEXTBOOK, WHEELSET_FIELDS, ["--no-progress"]),
    ("vehicle", "simulate", VEHICLE_TEXTBOOK, VEHICLE_FIELDS, ["--no-figures"]),
    ("vehicle", "stability", VEHICLE_TEXTBOOK, VEHICLE_FIELDS, ["--speeds", "30", "--no-progress"]),
    ("vehicle", "bifurcation", VEHICLE_TEXTBOOK, VEHICLE_FIELDS, ["--speeds", "30", "--workers", "0", "--no-progress"]),
    ("vehicle", "curving", VEHICLE_TEXTBOOK, VEHICLE_FIELDS, ["--radius", "1000", "--no-progress"]),
]


@pytest.mark.parametrize("group, command, config, fields, extra", OVERRIDE_TARGETS,
                         ids=[f"{t[0]}-{t[1]}" for t in OVERRIDE_TARGETS])
def test_a_bad_set_override_is_one_line_exit_2_and_nothing_written(group, command, config, fields, extra):
    @settings(suppress_health_check=[HealthCheck.too_slow])
    @given(bad_override(fields))
    def check(case):
        item, words = case
        scratch, root = _scratch()
        with scratch:
            before = tree_digest(root)
            out = root / "out"
            result = CliRunner().invoke(app, [group, command, str(config), "--set", item, *extra, "--out", str(out)])
            detail = f"--set {item!r}\noutput {result.output}"
            line = _one_line_exit_2(result, detail)
            assert all(_names(w, line) for w in words), detail
            assert not out.exists() and tree_digest(root) == before, detail

    check()


# ---------------------------------------------------------------------------------------
# Profile files


def _numeric_row(line: str) -> bool:
    try:
        [float(v) for v in line.split(",")]
    except ValueError:
        return False
    return True


@st.composite
def bad_profile(draw, kinds=("wheel", "rail")):
    """(bytes, words) of a valid CSV wheel or rail profile with one damage: a non-numeric, NaN or
    inf row, the file cut to a few rows, coordinates scaled (a unit slip), bytes of a binary."""
    kind = draw(st.sampled_from(kinds))
    lines = (MALFORMED / f"{kind}_ok.csv").read_text().splitlines()
    header, rows = [l for l in lines if not _numeric_row(l)], [l for l in lines if _numeric_row(l)]
    damage = draw(st.sampled_from(["text", "nan", "inf", "cut", "scale", "nul", "empty"]))
    at = draw(st.integers(0, len(rows) - 1))
    if damage in ("text", "nan", "inf"):
        y = rows[at].split(",")[0]
        rows[at] = f"{y},{ {'text': 'abc', 'nan': 'nan', 'inf': 'inf'}[damage] }"
    elif damage == "cut":
        rows = rows[:draw(st.integers(0, 3))]
    elif damage == "scale":
        factor = draw(st.sampled_from([1e3, 1e-3, 1e6]))
        rows = [",".join(f"{float(v) * factor:.9g}" for v in r.split(",")) for r in rows]
    text = "\n".join(header + rows) + "\n"
    data = text.encode()
    if damage == "nul":
        data = data[:at] + b"\x00" + data[at:]
    elif damage == "empty":
        data = b""
    return kind, data


def _geometry(kind: str, path: Path, out: Path) -> list[str]:
    return ["geometry", f"--{kind}", str(path), "--shift=-2:2:1", "--out", str(out / "table.csv")]


def _conicity(kind: str, path: Path, out: Path) -> list[str]:
    return ["conicity", f"--{kind}", str(path)]


def _geometry_figures(kind: str, path: Path, out: Path) -> list[str]:
    return ["geometry-figures", "--worn", str(path), "--out", str(out)]


PROFILE_TARGETS = [("geometry", _geometry, ("wheel", "rail")), ("conicity", _conicity, ("wheel", "rail")),
                   ("geometry-figures", _geometry_figures, ("wheel",))]


@pytest.mark.parametrize("name, command, kinds", PROFILE_TARGETS, ids=[t[0] for t in PROFILE_TARGETS])
def test_a_damaged_profile_file_is_one_line_exit_2_and_nothing_written(name, command, kinds):
    @settings(suppress_health_check=[HealthCheck.too_slow])
    @given(bad_profile(kinds))
    def check(case):
        kind, data = case
        _check(data, [], lambda path, out: command(kind, path, out), suffix=".csv")

    check()


# ---------------------------------------------------------------------------------------
# calibrate's measurements


@st.composite
def bad_measurements(draw):
    """A measurements CSV with one damage: a text, nan, inf or negative value, an unknown side,
    wheelset or column, a missing column, no rows, or its bytes (BOM and NUL, invalid UTF-8)."""
    header = ["wheelset", "side", "mileage_km", "flange_thickness_mm", "qr_mm"]
    rows = [["1", "left", "20000", "32.3", "10.6"], ["1", "right", "20000", "32.3", "10.6"],
            ["1", "left", "40000", "32.1", "10.4"]]
    damage = draw(st.sampled_from(["value", "side", "wheelset", "column", "missing", "no_rows", "nul", "latin1"]))
    at = draw(st.integers(0, len(rows) - 1))
    if damage == "value":
        column = draw(st.sampled_from([2, 3, 4]))
        # (a blank measure cell is "not measured", allowed: blank only the mileage)
        rows[at][column] = draw(st.sampled_from(["abc", "nan", "inf", "-inf", "-5", "1e999", "3,2"]
                                                + ([""] if column == 2 else [])))
    elif damage == "side":
        rows[at][1] = draw(st.sampled_from(["middle", "", "LEFTT", "3"]))
    elif damage == "wheelset":
        rows[at][0] = draw(st.sampled_from(["0", "-1", "9", "one", "1.5", ""]))
    elif damage == "column":
        header.append(draw(IDENT.filter(lambda k: k not in header and k not in (
            "flange_height_mm", "profile_file", "worn_area_mm2"))))
        rows = [r + ["1"] for r in rows]
    elif damage == "missing":
        drop = draw(st.sampled_from([0, 1, 2]))
        header.pop(drop)
        rows = [r[:drop] + r[drop + 1:] for r in rows]
    elif damage == "no_rows":
        rows = []
    text = "\n".join(",".join(r) for r in [header, *rows]) + "\n"
    data = text.encode()
    if damage == "nul":
        data = b"\xef\xbb\xbf" + data[:10] + b"\x00" + data[10:]
    elif damage == "latin1":
        data = data + b"1,left,60000,31.9,10.\xe9\n"
    return data


def test_damaged_measurements_are_one_line_exit_2_and_nothing_written():
    @settings(suppress_health_check=[HealthCheck.too_slow])
    @given(bad_measurements())
    def check(data):
        _check(data, [], lambda path, out: ["calibrate", str(PROFILE_WEAR), "--measurements", str(path), "--out",
                                            str(out), "--workers", "0", "--no-figures"], suffix=".csv")

    check()


# ---------------------------------------------------------------------------------------
# Commands that read a finished run


@pytest.fixture(scope="session")
def finished_runs(finished_run, tmp_path_factory) -> dict:
    """kind -> a finished run directory: the tiny disk run and a one-step profile-wear run of the
    wheelset example with short windows (about 5 s); do not modify, copy."""
    from profile_wear_example import short_example

    from railwear.profile_wear.config import build_profile_wear_config

    base = tmp_path_factory.mktemp("profile-wear")
    data = short_example({"warm_up": 0.5, "chunk": 0.25, "min_window": 0.5, "max_window": 0.5, "output_step": 0.01})
    data["outer"].update(max_steps=1, final_mileage_km=1e6)
    config = base / "short.toml"
    config.write_text(build_profile_wear_config(data).to_toml())
    result = CliRunner().invoke(app, ["profile-wear", str(config), "--out", str(base / "run"), "--workers", "0",
                                      "--no-figures"])
    assert result.exit_code == 0, result.output
    return {"disk": finished_run, "profile-wear": base / "run"}


RUN_DAMAGES = ["delete", "empty", "cut_10", "cut_50", "cut_90", "garbage", "other_kind"]


def _damage_run(run: Path, name: str, how: str, other: Path) -> None:
    path = run / name
    data = path.read_bytes() if path.is_file() else b""
    if how == "delete":
        path.unlink(missing_ok=True)
    elif how == "empty":
        path.write_bytes(b"")
    elif how.startswith("cut_"):
        path.write_bytes(data[:len(data) * int(how[4:]) // 100])
    elif how == "garbage":
        path.write_bytes(b"\x89HDF\r\n{not the file\x00" * 3)
    elif how == "other_kind":  # the same file of the other kind's run
        path.write_bytes((other / name).read_bytes())


RUN_TARGETS = [  # (name, kind of run, files damaged, command for (run, out, the other intact run))
    # the disk store rebuilds a damaged results.nc from the journal and the figures are drawn (6 s
    # each): one rebuild (cut) and the other kind's file (refused) keep the default suite short
    ("plot", "disk", ["results.nc"], lambda run, out, good: ["plot", str(run)]),
    ("run-resume", "disk", ["results.nc", "run.json", "summary.json"],
     lambda run, out, good: ["run", "--resume", str(run), "--quiet"]),
    ("profile-wear-plot", "profile-wear", ["results.nc"], lambda run, out, good: ["profile-wear-plot", str(run)]),
    ("profile-wear-export", "profile-wear", ["results.nc"],
     lambda run, out, good: ["profile-wear-export", str(run), "--mileage", "0", "--format", "csv", "--out", str(out)]),
    ("profile-wear-resume", "profile-wear", ["run.json"],
     lambda run, out, good: ["profile-wear", "--out", str(run), "--resume", "--workers", "0", "--no-figures"]),
    ("compare-disk", "disk", ["results.nc", "summary.json"],
     lambda run, out, good: ["compare", str(run), str(good), "--out", str(out)]),
    ("compare-profile-wear", "profile-wear", ["results.nc", "summary.json"],
     lambda run, out, good: ["compare", str(good), str(run), "--out", str(out)]),
]


@pytest.mark.parametrize("name, kind, files, command", RUN_TARGETS, ids=[t[0] for t in RUN_TARGETS])
def test_a_damaged_run_directory_is_exit_0_2_or_4_never_a_traceback(finished_runs, name, kind, files, command):
    """A run directory with one file deleted, emptied, cut, garbage or the other kind's: the
    command ends with 0 (what it needs is intact), 2 (one line, nothing written) or 4 (an
    invalid result, one warning line), never a traceback; the other run it reads is unchanged."""
    other = finished_runs["profile-wear" if kind == "disk" else "disk"]

    @settings(suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
    @given(st.sampled_from(files), st.sampled_from(["cut_50", "other_kind"] if name == "plot" else RUN_DAMAGES))
    def check(file, how):
        with tempfile.TemporaryDirectory() as scratch:
            root = Path(scratch)
            run, good, out = root / "run", root / "good", root / "out"
            shutil.copytree(finished_runs[kind], run)
            shutil.copytree(finished_runs[kind], good)
            _damage_run(run, file, how, other)
            good_before = tree_digest(good)
            result = CliRunner().invoke(app, command(run, out, good))
            detail = f"{file} {how}\noutput {result.output}"
            assert result.exit_code in (0, 2, 4), detail
            assert result.exception is None or isinstance(result.exception, SystemExit), detail
            assert "Traceback" not in result.output, detail
            if result.exit_code == 2:
                assert len([l for l in result.stderr.splitlines() if l.strip()]) == 1, detail
                assert not out.exists(), detail
            assert tree_digest(good) == good_before, detail

    check()


# ---------------------------------------------------------------------------------------
# Numeric options of every command


_OPTIONS = [  # (command before the option, the option, what follows it)
    (["run", "CONFIG", "--out", "OUT", "--quiet"], "--moment"),
    (["run", "CONFIG", "--out", "OUT", "--quiet"], "--final-time"),
    (["sweep", "CONFIG", "--out", "OUT", "--quiet"], "--workers"),
    (["wheelset", "simulate", "TEXTBOOK", "--out", "OUT", "--no-figures"], "--speed"),
    (["wheelset", "simulate", "TEXTBOOK", "--out", "OUT", "--no-figures"], "--duration"),
    (["wheelset", "simulate", "TEXTBOOK", "--out", "OUT", "--no-figures"], "--initial-lateral"),
    (["wheelset", "simulate", "TEXTBOOK", "--out", "OUT", "--no-figures"], "--output-step"),
    (["wheelset", "stability", "TEXTBOOK", "--out", "OUT", "--no-progress"], "--amplitude"),
    (["wheelset", "stability", "TEXTBOOK", "--out", "OUT", "--no-progress"], "--speeds"),
    (["wheelset", "bifurcation", "TEXTBOOK", "--speeds", "50", "--workers", "0", "--out", "OUT", "--no-progress"],
     "--duration"),
    (["wheelset", "bifurcation", "TEXTBOOK", "--speeds", "50", "--workers", "0", "--out", "OUT", "--no-progress"],
     "--large-disturbance"),
    (["wheelset", "bifurcation", "TEXTBOOK", "--speeds", "50", "--workers", "0", "--out", "OUT", "--no-progress"],
     "--small-disturbance"),
    (["wheelset", "bifurcation", "TEXTBOOK", "--speeds", "50", "--workers", "0", "--out", "OUT", "--no-progress"],
     "--threshold"),
    (["wheelset", "bifurcation", "TEXTBOOK", "--out", "OUT", "--workers", "0", "--no-progress"], "--speeds"),
    (["wheelset", "curving", "TEXTBOOK", "--out", "OUT", "--no-progress"], "--speed"),
    (["wheelset", "curving", "TEXTBOOK", "--out", "OUT", "--no-progress"], "--cant"),
    (["wheelset", "curving", "TEXTBOOK", "--out", "OUT", "--no-progress"], "--radius"),
    (["vehicle", "simulate", "VEHICLE", "--out", "OUT", "--no-figures"], "--speed"),
    (["vehicle", "simulate", "VEHICLE", "--out", "OUT", "--no-figures"], "--duration"),
    (["vehicle", "simulate", "VEHICLE", "--out", "OUT", "--no-figures"], "--initial-lateral"),
    (["vehicle", "simulate", "VEHICLE", "--out", "OUT", "--no-figures"], "--output-step"),
    (["vehicle", "stability", "VEHICLE", "--speeds", "30", "--out", "OUT", "--no-progress"], "--amplitude"),
    (["vehicle", "bifurcation", "VEHICLE", "--speeds", "30", "--workers", "0", "--out", "OUT", "--no-progress"],
     "--duration"),
    (["vehicle", "curving", "VEHICLE", "--radius", "1000", "--out", "OUT", "--no-progress"], "--speed"),
    (["vehicle", "curving", "VEHICLE", "--radius", "1000", "--out", "OUT", "--no-progress"], "--cant"),
    (["profile-wear", "PROFILE_WEAR", "--out", "OUT", "--workers", "0"], "--final-mileage"),
    (["profile-wear", "PROFILE_WEAR", "--out", "OUT", "--workers", "0"], "--timeout"),
    (["conicity"], "--amplitude"),
    (["conicity"], "--gauge"),
    (["conicity"], "--flange-back"),
    (["conicity"], "--radius"),
    (["geometry", "--out", "OUT/t.csv"], "--gauge"),
    (["geometry", "--out", "OUT/t.csv"], "--radius"),
    (["geometry", "--out", "OUT/t.csv"], "--yaw"),
    (["geometry", "--out", "OUT/t.csv"], "--shift"),
    (["creep", "--law", "polach", "--a", "6e-3", "--b", "4e-3", "--normal-force", "1e5", "--friction", "0.4", "--xi", "0:0.01:5", "--out", "OUT/c.csv"], "--poisson"),
    (["creep", "--law", "polach", "--a", "6e-3", "--b", "4e-3", "--normal-force", "1e5", "--friction", "0.4", "--xi", "0:0.01:5", "--out", "OUT/c.csv"], "--eta"),
    (["creep", "--law", "polach", "--a", "6e-3", "--b", "4e-3", "--normal-force", "1e5", "--friction", "0.4", "--xi", "0:0.01:5", "--out", "OUT/c.csv"], "--spin"),
    (["creep", "--law", "polach", "--a", "6e-3", "--b", "4e-3", "--normal-force", "1e5", "--friction", "0.4", "--xi", "0:0.01:5", "--out", "OUT/c.csv"], "--speed"),
    (["creep", "--law", "polach", "--a", "6e-3", "--b", "4e-3", "--normal-force", "1e5", "--friction", "0.4", "--xi", "0:0.01:5", "--out", "OUT/c.csv"], "--grid"),
    (["vehicle", "stability", "VEHICLE", "--out", "OUT", "--no-progress"], "--speeds"),
    (["vehicle", "bifurcation", "VEHICLE", "--workers", "0", "--out", "OUT", "--no-progress"], "--speeds"),
    (["vehicle", "curving", "VEHICLE", "--out", "OUT", "--no-progress"], "--radius"),
    (["calibrate", "PROFILE_WEAR", "--measurements", "MEASURED", "--out", "OUT", "--workers", "0"], "--scale-min"),
    (["calibrate", "PROFILE_WEAR", "--measurements", "MEASURED", "--out", "OUT", "--workers", "0"], "--scale-max"),
    (["profile-wear-export", "PW_RUN", "--format", "csv", "--out", "OUT"], "--mileage"),
    (["plot", "DISK_RUN"], "--times"),
    (["geometry-figures", "--worn", "WORN", "--out", "OUT"], "--at"),
    (["geometry-figures", "--worn", "WORN", "--out", "OUT"], "--worn-flange-back-y"),
    (["geometry-figures", "--worn", "WORN", "--out", "OUT"], "--gauge"),
    (["geometry-figures", "--worn", "WORN", "--out", "OUT"], "--flange-back"),
    (["geometry-figures", "--worn", "WORN", "--out", "OUT"], "--radius"),
    (["cosim", "driver", "CONFIG", "--exchange", "OUT/exchange", "--out", "OUT/run", "--quiet"], "--timeout"),
    # (a value let through would serve until --idle-timeout: 1 s, not for ever)
    (["cosim", "vehicle", "--exchange", "OUT"], "--idle-timeout"),
    (["cosim", "vehicle", "--exchange", "OUT", "--idle-timeout", "1"], "--throttle"),
    (["profile-wear-vehicle", "--exchange", "OUT"], "--idle-timeout"),
    (["profile-wear-vehicle", "--exchange", "OUT", "--idle-timeout", "1"], "--throttle"),
    (["sweep-study", "polygonisation-map", "--out", "OUT", "--workers", "1"], "--moments"),
]

NOT_A_NUMBER = st.sampled_from(["nan", "inf", "-inf", "1e999", "abc", "", "1,5x", "0x10"])


@pytest.mark.timeout(300)  # a serving command given a value it should refuse would wait for work for ever
@pytest.mark.parametrize("command, option", _OPTIONS, ids=[f"{' '.join(c[:2])} {o}" for c, o in _OPTIONS])
def test_a_numeric_option_given_no_finite_number_is_one_line_exit_2(finished_runs, command, option):
    """Typer parses 'nan' and 'inf' as floats: each command must refuse them itself."""

    @settings(suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
    @given(NOT_A_NUMBER)
    def check(value):
        scratch, root = _scratch()
        with scratch:
            out = root / "out"
            (root / "measured.csv").write_text(MEASUREMENTS)
            subs = {"CONFIG": str(root / "good.toml"), "OUT": str(out), "TEXTBOOK": str(TEXTBOOK),
                    "VEHICLE": str(VEHICLE_TEXTBOOK), "PROFILE_WEAR": str(PROFILE_WEAR),
                    "MEASURED": str(root / "measured.csv"), "PW_RUN": str(finished_runs["profile-wear"]),
                    "DISK_RUN": str(finished_runs["disk"]), "WORN": str(WORN)}
            args = [subs.get(a, a.replace("OUT", str(out))) for a in command] + [f"{option}={value}"]
            before = tree_digest(root)
            result = CliRunner().invoke(app, args)
            detail = f"{args}\noutput {result.output}"
            line = _one_line_exit_2(result, detail)
            assert option in line or option.lstrip("-").replace("-", "_") in line, detail
            assert not out.exists() and tree_digest(root) == before, detail

    check()


def test_the_fuzzer_covers_every_config_key():
    """Every key of every section can be mutated (a new key is fuzzed without editing this file)."""
    keys = {f"{s}.{k}" for s, k, _ in FIELDS}
    assert {"outer.final_time", "outer.min_step", "surface.nominal_radius", "model.moment"} <= keys
    assert all(_out_of_range(info) is not None for s, k, info in FIELDS if (s, k) == ("outer", "final_time"))
    wheelset = {f"{s}.{k}" for s, k, _ in WHEELSET_FIELDS}
    assert {"wheelset.mass", "profiles.inclination", "creep.friction", "inner.rtol", "simulation.speed"} <= wheelset
    profile_wear = {f"{s}.{k}" for s, k, _ in PROFILE_WEAR_FIELDS}
    assert {"outer.final_mileage_km", "outer.min_qr_mm", "simulation_set.warm_up", "wear.scale"} <= profile_wear
    # a key that may be None (yaw_stiffness: float | None) is fuzzed as the number it holds
    info = WheelsetRunConfig.model_fields["wheelset"].annotation.model_fields["yaw_stiffness"]
    assert _kind(info) == "float" and _out_of_range(info) is not None


# ---------------------------------------------------------------------------------------
# Every command has a target


def _command_paths() -> set[str]:
    """Every leaf command of `railwear` (its lazy commands loaded), as 'group command'."""
    import typer.main

    from railwear.cli import _LAZY_COMMANDS

    group = typer.main.get_command(app)
    for name in _LAZY_COMMANDS:
        group.load(name)

    def walk(command, prefix):
        subs = getattr(command, "commands", None)
        if not subs:
            return {prefix}
        return set().union(*(walk(c, f"{prefix} {n}".strip()) for n, c in subs.items()))

    return walk(group, "")


def _commands_of(args: list[str], paths: set[str]) -> str:
    two = " ".join(args[:2])
    return two if two in paths else args[0]


def _fuzzed_paths(paths: set[str]) -> set[str]:
    probe = Path("/nonexistent/input")
    covered = {_commands_of(command(probe, probe), paths) for _, _, command in FUZZ_TARGETS if command is not _calibrate}
    covered.add("calibrate")  # FUZZ_TARGETS' calibrate-config and the measurements test
    covered |= {f"{group} {command}" for group, command, *_ in OVERRIDE_TARGETS}
    covered |= {_commands_of(command("wheel", probe, probe), paths) for _, command, _ in PROFILE_TARGETS}
    covered |= {_commands_of(command(probe, probe, probe), paths) for *_, command in RUN_TARGETS}
    covered |= {_commands_of(command, paths) for command, _ in _OPTIONS}
    return covered


# Commands that read neither a config nor a run nor a number: their only input is --out (and a
# study's name), refused as a file in the way by tests/unit/cli/test_run_directory.py and here.
OUT_ONLY = {"creep-figures", "study fourier", "study collection-window", "study random-ground",
            "study growth-spectrum", "study polygonisation-map", "study high-speed", "study lateral",
            "study curvature-flow"}


@pytest.mark.parametrize("command", sorted(OUT_ONLY))
def test_an_out_only_command_refuses_a_file_as_out_in_one_line(command, tmp_path):
    path = tmp_path / "a file"
    path.write_text("kept")
    result = CliRunner().invoke(app, [*command.split(), "--out", str(path)])
    line = _one_line_exit_2(result, result.output)
    assert str(path) in line or "'a file'" in line or "a file" in line, line
    assert path.read_text() == "kept"


def test_every_command_is_fuzzed():
    """A command of `railwear --help` without a fuzz target fails here (add it to a table above)."""
    paths = _command_paths()
    assert {"compare", "calibrate", "profile-wear-export", "profile-wear", "profile-wear-plot", "plot", "run",
            "wheelset simulate", "vehicle simulate", "cosim driver", "cosim vehicle"} <= paths
    missing = paths - _fuzzed_paths(paths) - OUT_ONLY
    assert not missing, f"commands without a fuzz target: {sorted(missing)}"
