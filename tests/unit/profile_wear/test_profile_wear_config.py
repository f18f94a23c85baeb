"""Profile-wear config: validation messages, TOML round trip, limits and weights."""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest

from railwear.profile_wear.run import first_limit
from railwear.profile_wear.config import build_profile_wear_config, load_profile_wear_config
from railwear.io.config import ConfigError

EXAMPLE = Path(__file__).resolve().parents[3] / "configs" / "profile_wear_wheelset.toml"


def _data():
    return tomllib.loads(EXAMPLE.read_text())


def _refusal(data: dict, source: str) -> str:
    """The one-line message of the ConfigError that ``data`` (from ``source``) raises."""
    with pytest.raises(ConfigError) as err:
        build_profile_wear_config(data, source=source)
    return str(err.value)


def test_example_config_loads_and_round_trips_through_toml():
    cfg = load_profile_wear_config(EXAMPLE)
    assert [c.name for c in cfg.simulation_set.cases] == ["tangent-a", "tangent-b", "R1000-right", "R1000-left",
                                                          "R500-right", "R500-left", "R300-right", "R300-left"]
    np.testing.assert_allclose(cfg.simulation_set.weights.sum(), 1.0, rtol=0, atol=1e-15)
    again = build_profile_wear_config(tomllib.loads(cfg.to_toml()))
    assert again.model_dump() == cfg.model_dump()


@pytest.mark.parametrize("edit, words", [
    (lambda d: d["wear"].update(scale=-1.0), ["wear.scale", "-1.0"]),
    (lambda d: d["outer"].update(max_depth=0.5), ["outer.max_depth", "0.5"]),
    (lambda d: d["simulation_set"]["cases"][0].update(weight=0.0), ["simulation_set.cases.0.weight", "0.0"]),
    (lambda d: d["simulation_set"]["cases"][0].update(spede=3.0), ["unknown key", "spede"]),
    (lambda d: d["simulation_set"]["cases"][1].update(name="tangent-a"), ["tangent-a", "twice"]),
    (lambda d: d["model"].update(name="disk"), ["model.name", "disk", "wheelset"]),
    (lambda d: d["wear"].update(law="magic"), ["wear.law", "magic"]),
    (lambda d: d["outer"].update(depth_control="smoothed"), ["outer.depth_control", "smoothed", "'collected' or 'applied'"]),
    # R300-left at 19 m/s: 30 m take 1.58 s, longer than the 1-s warm-up
    (lambda d: d["simulation_set"]["cases"][7].update(transition=30.0), ["R300-left", "30.0 m", "1.58 s", "warm_up"]),
    (lambda d: d["simulation_set"]["cases"][0].update(transition=10.0), ["tangent-a", "transition", "curve"]),
])
def test_bad_values_name_the_key_and_the_value(edit, words):
    data = _data()
    edit(data)
    text = _refusal(data, "x.toml")
    assert text.startswith("x.toml") and "\n" not in text
    for w in words:
        assert w in text, text


def _entry(mileage, sd, conicity):
    return {"state": {"attrs": {"mileage_km": mileage}},
            "measures": {"flange_thickness_mm": {"left": sd, "right": sd + 1}, "flange_height_mm": {"left": 28, "right": 28},
                         "qr_mm": {"left": 10, "right": 10}, "equivalent_conicity": conicity}}


def test_first_limit_is_interpolated_linearly_between_the_steps_around_the_crossing():
    cfg = build_profile_wear_config(_data())
    entries = [_entry(0.0, 32.5, 0.18), _entry(1000.0, 30.0, 0.20), _entry(2000.0, 27.0, 0.25)]
    name, at, where = first_limit(entries, cfg.outer)   # Sd limit 28 mm: crossed between 1000 and 2000 km
    assert name == "flange_thickness"
    assert where == "left"                              # the left flange is the thinner one (sd vs sd + 1)
    assert at == pytest.approx(1000.0 + (28.0 - 30.0) / (27.0 - 30.0) * 1000.0, rel=1e-12)
    assert first_limit(entries[:2], cfg.outer) is None


@pytest.mark.parametrize("index, key, value, hint", [
    (2, "transition", 15000.0, "looks like mm: the unit is m, e.g. 15)"),
    (0, "speed", 160.0, "looks like km/h: the unit is m/s, e.g. 44.44)"),  # 160 km/h: inside 100 m/s
    (4, "radius", 0.5, "looks like km: the unit is m, e.g. 500)"),
])
def test_a_case_value_in_another_unit_is_named_as_looking_like_it(index, key, value, hint):
    data = _data()
    data["simulation_set"]["cases"][index][key] = value
    text = _refusal(data, "cfg.toml")
    assert "\n" not in text and f"'simulation_set.cases.{index}.{key}'" in text and hint in text


@pytest.mark.parametrize("section, key, value, hint", [
    ("profiles", "gauge", 1435.0, "looks like mm: the unit is m, e.g. 1.435)"),
    ("wheelset", "nominal_radius", 460.0, "looks like mm: the unit is m, e.g. 0.46)"),
    ("wear", "smoothing_length", 2.0, "looks like mm: the unit is m, e.g. 0.002)"),
    ("outer", "max_depth", 0.15, "looks like mm: the unit is m, e.g. 0.00015)"),
    ("wheelset", "suspension_half_spacing", 1000.0, "looks like mm: the unit is m, e.g. 1)"),
    ("wheelset", "axle_load", 110.0, "looks like kN: the unit is N, e.g. 1.1e+05)"),
    ("wheelset", "axle_load", 22.5, "looks like kN or t: the unit is N, e.g. 2.25e+04 (kN) or 2.206e+05 (t))"),
    ("wheelset", "mass", 1.813, "looks like t: the unit is kg, e.g. 1813)"),
    ("normal", "youngs_modulus", 210.0, "looks like GPa: the unit is Pa, e.g. 2.1e+11)"),
    ("normal", "youngs_modulus", 210000.0, "looks like MPa: the unit is Pa, e.g. 2.1e+11)"),
    # wheels are named by their diameter ("920 mm wheels"); 0.92 m was a valid radius before
    ("wheelset", "nominal_radius", 0.92, "looks like a diameter: the unit is m (the radius), e.g. 0.46)"),
    ("wheelset", "nominal_radius", 920.0, "looks like a diameter in mm: the unit is m (the radius), e.g. 0.46)"),
])
def test_a_value_in_another_unit_is_refused_and_named(section, key, value, hint):
    """A length in mm is named as looking like mm. A 1.8-kg wheelset, steel of 210 Pa and a
    0.92-m wheel radius (a 920-mm wheel's diameter) were accepted before (and 110 or 22.5 N of axle load refused by the weight check only,
    without naming kN); the physical ranges (1-60 t of axle load, 100-10,000 kg of wheelset,
    1e10-1e12 Pa, radius 0.2-0.75 m) refuse them and the hint names what was typed."""
    data = _data()
    data.setdefault(section, {})[key] = value
    text = _refusal(data, "cfg.toml")
    assert "\n" not in text and f"'{section}.{key}'" in text and hint in text


def test_a_case_axle_load_below_the_wheelset_weight_is_refused():
    """[wheelset] axle_load has this check; a case's own axle_load replaced it unchecked."""
    data = _data()
    data["simulation_set"]["cases"][3]["axle_load"] = 1.5e4  # in range (1e4..6e5 N), below m g = 17,786 N
    text = _refusal(data, "cfg.toml")
    assert "\n" not in text and "simulation_set.cases.3.axle_load (15000.0 N, case 'R1000-left')" in text
    assert "m g = 17785.5 N" in text


def test_a_curve_case_at_a_speed_in_kmh_is_refused_naming_the_case():
    # R500-right (500 m, 100 mm cant) at 90 "m/s" meant as 90 km/h = 25 m/s: 15.55 m/s^2
    data = _data()
    data["simulation_set"]["cases"][4].update(speed=90.0)
    text = _refusal(data, "x.toml")
    assert text.startswith("x.toml: [simulation_set.cases.4]: case 'R500-right': speed 90 m/s in a 500-m curve")
    assert "15.5 m/s^2" in text and "it looks like km/h: the unit is m/s, e.g. 25" in text and "\n" not in text, text


@pytest.mark.parametrize("value, hint", [(40, "e.g. 0.025 for 1:40"), (20.0, "e.g. 0.05 for 1:20"), (0.5, None)])
def test_a_rail_inclination_given_as_the_n_of_1_to_n_is_named(value, hint):
    # 1:40 is 0.025; 0.5 is beyond the bound read either way (1/0.5 = 2), so it gets no hint
    data = _data()
    data["profiles"]["inclination"] = value
    text = _refusal(data, "x.toml")
    assert "profiles.inclination" in text and str(value) in text
    if hint is None:
        assert "1:n" not in text, text
    else:
        assert "it looks like the n of 1:n: give the ratio 1/n" in text and hint in text, text


def test_a_wear_law_parameter_is_checked_on_loading_not_in_the_run():
    # before, hardness = 300 (HB) ran and ended after the first collections with "depth 87.59 mm
    # in one update exceeds max_depth" (rc 4), and a misspelt parameter with a traceback (rc 1)
    data = _data()
    data["wear"].update(law="archard", parameters={"hardness": 300.0, "k": 1e-4})
    text = _refusal(data, "x.toml")
    assert text.startswith("x.toml: [wear]: wear law 'archard': hardness = 300.0 is outside 5e+08..2e+10 Pa"), text
    assert "HB or HV" in text and "[wear.parameters]" in text and "\n" not in text


@pytest.mark.parametrize("key, value, words", [
    # the example's wheelset: 1813 kg, 1120 and 112 kg m^2 (radii of gyration 0.786 and 0.249 m)
    ("yaw_inertia", 1.12, ["sqrt(I/m) = 0.0249 m", "it looks like t m^2: the unit is kg m^2, e.g. 1120"]),
    ("spin_inertia", 0.112, ["sqrt(I/m) = 0.00786 m", "e.g. 112"]),
    ("yaw_inertia", 1.0e6, ["sqrt(I/m) = 23.5 m", "0.2..1.5 m"]),
])
def test_a_moment_of_inertia_off_a_wheelsets_radius_of_gyration_is_refused(key, value, words):
    data = _data()
    data["wheelset"][key] = value
    text = _refusal(data, "x.toml")
    assert text.startswith(f"x.toml: [wheelset]: {key} = "), text
    for w in words:
        assert w in text, text
    if value > 1e3:
        assert "t m^2" not in text


def test_a_speed_beyond_any_reading_gets_no_unit_hint():
    data = _data()
    data["simulation_set"]["cases"][0]["speed"] = 900.0  # 250 m/s in km/h: still beyond 100 m/s
    text = _refusal(data, "cfg.toml")
    assert "'simulation_set.cases.0.speed'" in text and "looks like" not in text


def test_a_value_out_of_range_that_is_not_a_length_gets_no_mm_hint():
    data = _data()
    data["creep"]["friction"] = 4.0  # dimensionless: /1000 would be in range, but it is no length
    text = _refusal(data, "cfg.toml")
    assert "'creep.friction'" in text and "mm" not in text


def test_a_curve_case_is_entered_over_its_transition():
    """The case's transition reaches the wheelset model's track, for curves only."""
    from railwear.profile_wear.collect import case_run_config

    cfg = load_profile_wear_config(EXAMPLE)
    by_name = {c.name: c for c in cfg.simulation_set.cases}
    assert case_run_config(cfg, by_name["R300-left"]).track.transition_in == 15.0
    assert case_run_config(cfg, by_name["tangent-a"]).track.transition_in == 0.0


MALFORMED = Path(__file__).resolve().parents[2] / "data" / "malformed"


def _files(wheel, rail, **csv) -> dict:
    data = _data()
    data["profiles"].update(kind="files", wheel_file=str(MALFORMED / wheel), rail_file=str(MALFORMED / rail), **csv)
    for key in ("wheel", "rail"):
        data["profiles"].pop(key, None)
    return data


def _mirrored_rail(tmp_path) -> Path:
    """rail_ok.csv with y negated (the settings apply to both files of a config)."""
    lines = (MALFORMED / "rail_ok.csv").read_text().splitlines()
    rows = [line if not line[:1].isdigit() and not line.startswith("-") else
            (line[1:] if line.startswith("-") else "-" + line) for line in lines]
    path = tmp_path / "rail_mirrored.csv"
    path.write_text("\n".join(rows) + "\n")
    return path


@pytest.mark.parametrize("wheel, rail, csv", [
    ("wheel_mirrored.csv", None, {"csv_mirror": True}),       # both files' y negated
    ("wheel_z_up.csv", "rail_z_up.csv", {"csv_z_up": True}),  # both files' z negated
])
def test_csv_settings_read_mirrored_or_upside_down_files_as_the_plain_ones(wheel, rail, csv, tmp_path):
    """[profiles] csv_mirror / csv_z_up undo the CSV files' flipped axis: the starting profiles
    are those of the plain files bit for bit (negating a decimal number is exact)."""
    from railwear.profile_wear.run import initial_state

    plain = initial_state(build_profile_wear_config(_files("wheel_ok.csv", "rail_ok.csv")))
    flipped = initial_state(build_profile_wear_config(_files(wheel, rail or _mirrored_rail(tmp_path), **csv)))
    for name in ("wheel_left", "wheel_right", "rail_left", "rail_right"):
        np.testing.assert_array_equal(flipped[name].profile.y, plain[name].profile.y)
        np.testing.assert_array_equal(flipped[name].profile.z, plain[name].profile.z)


def test_a_mirrored_csv_without_the_setting_names_the_config_key():
    from railwear.profile_wear.run import initial_state
    from railwear.profiles.profile import ProfileError

    with pytest.raises(ProfileError) as info:
        initial_state(build_profile_wear_config(_files("wheel_mirrored.csv", "rail_ok.csv")))
    assert "wheel_mirrored.csv" in str(info.value) and "config [profiles] csv_mirror = true" in str(info.value)


def test_a_csv_unit_outside_the_list_is_rejected_naming_the_key():
    text = _refusal(_files("wheel_ok.csv", "rail_ok.csv", csv_unit="cm"), "cfg.toml")
    assert "'profiles.csv_unit'" in text and "'cm'" in text


VEHICLE_EXAMPLE = EXAMPLE.parent / "profile_wear.toml"


def test_the_vehicle_example_loads_splits_its_conditions_and_round_trips_through_toml():
    from railwear.profile_wear.config import VehicleProfileWearConfig

    cfg = load_profile_wear_config(VEHICLE_EXAMPLE)
    assert isinstance(cfg, VehicleProfileWearConfig) and cfg.n_wheelsets == 2 and cfg.wear.scale == 1.0
    cases = {c.name: c for c in cfg.simulation_set.cases}
    # the R 500 m curve of weight 0.075 split 70/30 into dry and wet: 0.0525 and 0.0225 of the mileage
    assert cases["R500-right/dry"].weight == pytest.approx(0.0525, rel=1e-12)
    assert cases["R500-right/wet"].weight == pytest.approx(0.0225, rel=1e-12)
    assert cases["R500-right/wet"].friction == 0.25 and cases["R500-right/dry"].friction is None
    np.testing.assert_allclose(cfg.simulation_set.weights.sum(), 1.0, rtol=0, atol=1e-15)
    again = build_profile_wear_config(tomllib.loads(cfg.to_toml()))  # the split cases, written out
    assert again.model_dump() == cfg.model_dump()


@pytest.mark.parametrize("edit, words", [
    (lambda d: d["simulation_set"]["cases"][4]["conditions"][1].update(friction="0.25"),
     ["conditions", "friction"]),
    (lambda d: d["simulation_set"]["cases"][4]["conditions"][1].update(weight=-1.0), ["conditions", "weight"]),
    (lambda d: d["simulation_set"]["cases"][4].update(conditions=[]), ["conditions", "non-empty"]),
    (lambda d: d["simulation_set"]["cases"][0].update(axle_load=1.2e5), ["axle_load", "car_body"]),
    (lambda d: d["wear"].update(wheel_profiles="each"), ["wear.wheel_profiles", "each"]),
])
def test_vehicle_profile_wear_mistakes_are_named(edit, words):
    data = tomllib.loads(VEHICLE_EXAMPLE.read_text())
    edit(data)
    message = _refusal(data, "v.toml")
    for word in words:
        assert word in message, message


def test_a_torque_on_the_wheelset_model_is_refused_with_the_model_to_use():
    data = _data()
    data["simulation_set"]["cases"][0]["torque"] = 1000.0
    assert 'name = "vehicle"' in _refusal(data, "w.toml")


def test_first_limit_names_the_wheelset_and_side_on_a_vehicle():
    cfg = build_profile_wear_config(_data())

    def entry(mileage, lead, trail):
        sd = {"wheelset1_left": lead, "wheelset1_right": lead + 0.5, "wheelset2_left": trail, "wheelset2_right": trail}
        return {"state": {"attrs": {"mileage_km": mileage}},
                "measures": {"flange_thickness_mm": sd, "flange_height_mm": {k: 28.0 for k in sd},
                             "qr_mm": {k: 10.0 for k in sd}, "equivalent_conicity": {"wheelset1": 0.2, "wheelset2": 0.2}}}

    name, at, where = first_limit([entry(0.0, 32.5, 32.5), entry(1000.0, 27.0, 32.4)], cfg.outer)
    assert (name, where) == ("flange_thickness", "wheelset1_left")
    assert at == pytest.approx(1000.0 * (28.0 - 32.5) / (27.0 - 32.5), rel=1e-12)


MEASURED_EXAMPLE = EXAMPLE.parent / "profile_wear_measured.toml"


@pytest.mark.parametrize("edit, words", [
    (lambda d: d["wheelset_profiles"].pop(), ["wheelset_profiles", "1 entries", "2 wheelsets"]),
    (lambda d: d["wear"].update(wheel_profiles="shared"), ["wheelset_profiles", "shared"]),
    (lambda d: (d["profiles"].update(kind="standard"), d["profiles"].pop("rail_file_right")),
     ["wheelset_profiles", "files"]),
])
def test_wheelset_profiles_mistakes_are_named(edit, words):
    data = tomllib.loads(MEASURED_EXAMPLE.read_text())
    edit(data)
    message = _refusal(data, "m.toml")
    for word in words:
        assert word in message, message


def test_a_right_side_file_without_files_is_refused():
    data = _data()
    data["profiles"]["rail_file_right"] = "x.prr"
    assert "rail_file_right" in _refusal(data, "w.toml")
