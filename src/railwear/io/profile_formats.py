"""Profile files: SIMPACK ``.prw``/``.prr``, MiniProf ``.ban``/``.whl``, plain 2-column text.

Every reader returns a :class:`railwear.profiles.Profile` in railwear's convention (SI, y to
the field side with the flange/gauge face at -y, z downward), so a file that stores its
points mirrored (``mirror.y = 1``) reads as the unmirrored profile.

SIMPACK processing keys honoured, in SIMPACK's numbered order: ``shift.y/z`` (2),
``rotate`` (3, in the angle unit), ``bound.y/z.min/max`` (4, inactive when min > max),
``mirror.y/z`` (5), ``inversion`` (6, point order), ``units.len.f``/``units.ang.f`` (7,
user unit per metre / per radian). ``point.dist.min`` (1) drops points closer than that.
Comments start with ``!`` (SIMPACK) or ``#``; a third column (weights) is ignored.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from railwear.profiles import Profile, ProfileError


class ProfileFormatError(ProfileError):
    """A profile file cannot be read; the message names the file and line."""


_NUM = re.compile(r"^[\s\"']*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eEdD][-+]?\d+)?)[\s,;]+([-+]?(?:\d+\.?\d*|\.\d+)(?:[eEdD][-+]?\d+)?)")


def _strip_comment(line: str) -> str:
    i = line.find("!")
    return line if i < 0 else line[:i]


def _value(raw: str):
    raw = raw.strip()
    if raw.startswith(("'", '"')):
        return raw.strip("'\"")
    try:
        return float(raw.replace("D", "e").replace("d", "e"))
    except ValueError:
        return raw


def parse_simpack(path: str | Path) -> tuple[dict, dict, np.ndarray]:
    """Raw contents of a SIMPACK profile: (header keys, spline keys, points (n, 2+) as stored)."""
    path = Path(path)
    try:
        lines = path.read_text(errors="replace").splitlines()
    except OSError as exc:
        raise ProfileFormatError(f"{path}: cannot read ({exc})") from exc
    header, spline, pts = {}, {}, []
    block = None
    for no, line in enumerate(lines, start=1):
        text = _strip_comment(line).strip()
        if not text:
            continue
        low = text.lower()
        if low in ("header.begin", "spline.begin", "point.begin"):
            block = low.split(".")[0]
            continue
        if low in ("header.end", "spline.end"):
            block = None
            continue
        if low == "point.end":
            block = "spline"
            continue
        if block == "point":
            parts = text.replace(",", " ").split()
            try:
                pts.append([float(v.replace("D", "e").replace("d", "e")) for v in parts])
            except ValueError:
                raise ProfileFormatError(f"{path}:{no}: not a point: {line.strip()!r}") from None
            if len(pts[-1]) < 2:
                raise ProfileFormatError(f"{path}:{no}: a point needs y and z, got {line.strip()!r}")
            continue
        if "=" in text and block in ("header", "spline"):
            key, raw = text.split("=", 1)
            (header if block == "header" else spline)[key.strip().lower()] = _value(raw)
    if not pts:
        raise ProfileFormatError(f"{path}: no points between point.begin and point.end")
    width = min(len(p) for p in pts)
    return header, spline, np.array([p[:width] for p in pts], dtype=float)


def _num(d: dict, key: str, default: float, path) -> float:
    v = d.get(key, default)
    if not isinstance(v, float) or not math.isfinite(v):
        raise ProfileFormatError(f"{path}: header key {key} must be a number, got {v!r}")
    return v


def read_simpack(path: str | Path, kind: str | None = None, smoothing: float | None = None,
                 allow_overhang: bool = True) -> Profile:
    """Read a SIMPACK ``.prw`` (wheel) / ``.prr`` (rail) profile into SI units."""
    path = Path(path)
    header, spline, pts = parse_simpack(path)
    yz = pts[:, :2].copy()
    ftype = header.get("type")
    if kind is None:
        if ftype in (0.0, 1.0):
            kind = "wheel" if ftype == 1.0 else "rail"
        else:
            kind = "wheel" if path.suffix.lower() == ".prw" else "rail"
    # 1: minimum point distance
    dmin = _num(spline, "point.dist.min", 0.0, path)
    if dmin > 0.0:
        keep = [0]
        for i in range(1, len(yz)):
            if math.hypot(*(yz[i] - yz[keep[-1]])) >= dmin:
                keep.append(i)
        yz = yz[keep]
    # 2: shift, 3: rotation about x (angle unit -> rad)
    yz += [_num(spline, "shift.y", 0.0, path), _num(spline, "shift.z", 0.0, path)]
    ang_f = _num(spline, "units.ang.f", 1.0, path)
    len_f = _num(spline, "units.len.f", 1.0, path)
    if ang_f <= 0 or len_f <= 0:
        raise ProfileFormatError(f"{path}: unit factors must be > 0 (units.len.f={len_f}, units.ang.f={ang_f})")
    rot = _num(spline, "rotate", 0.0, path) / ang_f
    if rot:
        c, s = math.cos(rot), math.sin(rot)
        yz = np.column_stack([c * yz[:, 0] - s * yz[:, 1], s * yz[:, 0] + c * yz[:, 1]])
    # 4: bounds (a bound pair with min > max is inactive)
    for j, ax in enumerate("yz"):
        lo = _num(spline, f"bound.{ax}.min", 1.0, path)
        hi = _num(spline, f"bound.{ax}.max", 0.0, path)
        if lo <= hi:
            yz = yz[(yz[:, j] >= lo) & (yz[:, j] <= hi)]
    # 5: mirroring, 6: inversion of the point order
    if _num(spline, "mirror.y", 0.0, path) == 1.0:
        yz[:, 0] = -yz[:, 0]
    if _num(spline, "mirror.z", 0.0, path) == 1.0:
        yz[:, 1] = -yz[:, 1]
    if _num(spline, "inversion", 0.0, path) == 1.0:
        yz = yz[::-1]
    # 7: units (user length per metre)
    yz = yz / len_f
    meta = {"header": header, "spline": spline, "format": "simpack"}
    if smoothing is None:
        smoothing = 0.0
    return Profile(yz[:, 0], yz[:, 1], kind=kind, smoothing=smoothing, allow_overhang=allow_overhang,
                   name=path.stem, source=str(path), meta=meta)


def _read_numeric_rows(path: Path, min_cols: int = 2) -> tuple[dict, np.ndarray]:
    keys, rows = {}, []
    try:
        lines = path.read_text(errors="replace").splitlines()
    except OSError as exc:
        raise ProfileFormatError(f"{path}: cannot read ({exc})") from exc
    for line in lines:
        text = line.split("#", 1)[0].strip()
        if not text:
            continue
        m = _NUM.match(text)
        if m:
            rows.append([float(m.group(1).replace("D", "e")), float(m.group(2).replace("D", "e"))])
        elif "=" in text:
            k, v = text.strip("\"'").split("=", 1)
            keys[k.strip()] = v.strip()
    if len(rows) < 2:
        raise ProfileFormatError(f"{path}: found {len(rows)} numeric rows with at least {min_cols} columns")
    return keys, np.array(rows)


def read_miniprof(path: str | Path, kind: str | None = None, mirror_y: bool | None = None,
                  z_down: bool | None = None, smoothing: float = 0.0, allow_overhang: bool = True) -> Profile:
    """Read a MiniProf ``.ban`` (rail) / ``.whl`` (wheel) text file, columns X, Y [mm].

    MiniProf measures with X towards the gauge face (rail) or the flange (wheel), so by default
    X is mirrored to railwear's y (``mirror_y``). The vertical direction differs between tools:
    unless ``z_down`` is given it is detected from the shape (a rail head's ends lie below its
    middle, a wheel's flange tip is its lowest point).
    """
    path = Path(path)
    keys, xy = _read_numeric_rows(path)
    if kind is None:
        kind = "wheel" if path.suffix.lower() == ".whl" else "rail"
    y, v = xy[:, 0].copy(), xy[:, 1].copy()
    if z_down is None:
        med = np.median(v)
        if kind == "rail":
            z_down = 0.5 * (v[0] + v[-1]) > med
        else:
            z_down = (v.max() - med) > (med - v.min())
    z = v if z_down else -v
    if mirror_y is None:
        mirror_y = True
    if mirror_y:
        y = -y
    meta = {"keys": keys, "format": "miniprof", "mirror_y": mirror_y, "z_down": bool(z_down)}
    return Profile(y * 1e-3, z * 1e-3, kind=kind, smoothing=smoothing, allow_overhang=allow_overhang,
                   name=path.stem, source=str(path), meta=meta)


def read_columns(path: str | Path, kind: str = "rail", unit: float = 1e-3, z_down: bool = True,
                 mirror_y: bool = False, smoothing: float = 0.0, allow_overhang: bool = True) -> Profile:
    """Read plain two-column text (comma, semicolon or whitespace separated; ``#`` comments;
    a non-numeric header line is skipped): y, z in ``unit`` metres (default mm), z downward
    unless ``z_down=False``."""
    path = Path(path)
    if not (np.isfinite(unit) and unit > 0):
        raise ProfileFormatError(f"{path}: unit must be a positive length in metres, got {unit!r}")
    _, yz = _read_numeric_rows(path)
    y = yz[:, 0] * unit
    z = yz[:, 1] * unit
    if mirror_y:
        y = -y
    if not z_down:
        z = -z
    return Profile(y, z, kind=kind, smoothing=smoothing, allow_overhang=allow_overhang,
                   name=path.stem, source=str(path), meta={"format": "columns"})


def read_profile(path: str | Path, kind: str | None = None, **options) -> Profile:
    """Read any supported profile file, chosen by suffix (.prw/.prr, .ban/.whl, else columns)."""
    path = Path(path)
    suffix = path.suffix.lower()
    if not path.is_file():
        raise ProfileFormatError(f"profile file not found: {path}")
    if suffix in (".prw", ".prr"):
        return read_simpack(path, kind=kind, **options)
    if suffix in (".ban", ".whl"):
        return read_miniprof(path, kind=kind, **options)
    if kind is None:
        raise ProfileFormatError(f"{path}: say whether this column file is a wheel or a rail (kind=...)")
    return read_columns(path, kind=kind, **options)


def write_columns(profile: Profile, path: str | Path, unit: float = 1e-3) -> Path:
    """Write y, z (z downward) as CSV in ``unit`` metres (default mm) with a header comment."""
    path = Path(path)
    name = {1e-3: "mm", 1.0: "m"}.get(unit, f"{unit:g} m")
    with path.open("w") as fh:
        fh.write(f"# railwear {profile.kind} profile {profile.name}: y lateral (field side +), "
                 f"z downward, unit {name}\n")
        fh.write("y,z\n")
        for y, z in zip(profile.y / unit, profile.z / unit):
            fh.write(f"{y:.9f},{z:.9f}\n")
    return path


def write_simpack(profile: Profile, path: str | Path, mirror_y: bool = False, inversion: bool = False,
                  comment: str = "") -> Path:
    """Write a SIMPACK profile (.prw for wheels, .prr for rails) in mm. With ``mirror_y`` the
    points are stored mirrored and flagged ``mirror.y = 1``, so readers get the profile back."""
    path = Path(path)
    y = profile.y * 1e3
    z = profile.z * 1e3
    if mirror_y:
        y = -y
    pts = np.column_stack([y, z])
    if inversion:
        pts = pts[::-1]
    text = comment or f"written by railwear: {profile.name}"
    lines = [
        "! SIMPACK rail-wheel profile written by railwear",
        "header.begin",
        "  version = 1",
        f"  type = {1 if profile.kind == 'wheel' else 0}   ! 0=rail profile, 1=wheel profile",
        "header.end",
        "spline.begin",
        f"  approx.smooth = {profile.smoothing:.6e}",
        f"  comment = '{text}'",
        f"  mirror.y = {1 if mirror_y else 0}",
        "  mirror.z = 0",
        f"  inversion = {1 if inversion else 0}",
        "  units.len.f = 1000.",
        "  units.ang.f = 1.",
        "  point.begin",
    ]
    lines += [f"    {a:.9f}  {b:.9f}" for a, b in pts]
    lines += ["  point.end", "spline.end", ""]
    path.write_text("\n".join(lines))
    return path
