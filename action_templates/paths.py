"""Where the shipped data lives: soils, templates and worlds, in a checkout and installed.

The folders sit at the top of the source checkout; ``action_templates/data/`` holds a
symbolic link to each, which setuptools follows when it builds a wheel, so an installed
package has them as real folders at the same place. Where a checkout has no symbolic links
(a clone with ``core.symlinks`` off), the top-level folders are used directly.
"""

from __future__ import annotations

from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent
#: The source checkout (its tests and docs); not meaningful for an installed package.
PROJECT_ROOT = PACKAGE_DIR.parent
SCHEMAS_DIR = PACKAGE_DIR / "schemas"


def shipped_folder(name: str) -> Path:
    """Return the shipped data folder ``name`` (``soils``, ``templates`` or ``worlds``)."""
    packaged = PACKAGE_DIR / "data" / name
    return packaged.resolve() if packaged.is_dir() else PROJECT_ROOT / name


SOILS_DIR = shipped_folder("soils")
TEMPLATES_DIR = shipped_folder("templates")
WORLDS_DIR = shipped_folder("worlds")
