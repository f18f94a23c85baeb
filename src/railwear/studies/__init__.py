"""The paper's numerical studies on the disk benchmark (paper sec. 4.3, 5, 5.1), one command each.

Each study module exposes ``run_study(out: Path, ...) -> list[Path]`` that writes its
tables (CSV/JSON) and figures (PNG) into ``out``; the small pure functions it is built
from are public so tests can check the physics directly. ``railwear study NAME --out DIR``
(:mod:`railwear.studies.commands`) runs them.
"""
