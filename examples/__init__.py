"""The example scenes (TOML), one per scene of the paper; installed as package data of ``gnrvdw.examples``.

The report reads its paper scenes from here, so a user's copy of any of them runs the same scene.
"""

from pathlib import Path

EXAMPLES_DIR = Path(__file__).resolve().parent


def example_path(name: str) -> Path:
    """The scene file ``NAME.toml`` of the examples; a ValueError naming the allowed names if there is none."""
    path = EXAMPLES_DIR / f"{name}.toml"
    if not path.is_file():
        raise ValueError(f"no example scene {name!r}; allowed: {', '.join(example_names())}")
    return path


def example_names() -> list[str]:
    """The names of every example scene, sorted."""
    return sorted(p.stem for p in EXAMPLES_DIR.glob("*.toml"))
