"""The JSON Schemas (draft 2020-12) of mdcopt's three documents, shipped with the package.

``mdcopt schema instance|plan|result`` prints them. The schemas say what a document
looks like; the parser (:mod:`mdcopt.io`) checks the rest (unique ids, finite powers of
the energy model, task ids that exist), so a document the parser accepts always meets
its schema, and a schema-valid document may still be refused, with a reason.
"""

from __future__ import annotations

import json
from importlib.resources import files
from typing import Any

from mdcopt.errors import OptionError

SCHEMAS = ("instance", "plan", "result")


def schema_text(name: str) -> str:
    """The schema document ``name`` as shipped (JSON text)."""
    if name not in SCHEMAS:
        raise OptionError(f"must be one of {', '.join(SCHEMAS)}, got {name!r}", "schema")
    return (files("mdcopt") / "schemas" / f"{name}.schema.json").read_text(encoding="utf-8")


def schema(name: str) -> dict[str, Any]:
    """The schema ``name`` as a dict."""
    doc: dict[str, Any] = json.loads(schema_text(name))
    return doc
