"""The README's parameter tables say what the schemas declare: every parameter, its type, default, liveness.

The README's "Parameters" section has one `### \\`executable\\`` table per executable with the
columns parameter | type | default | live | meaning. The values are read from the README's
own text (its default cells parsed as `-p name:=value` reads them), and compared with the
schema each node declares.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import pytest
from test_help import SCHEMAS

from ros_adapters.node_support import TYPE_NAMES

README = Path(__file__).resolve().parents[1] / "README.md"
TABLE_HEADER = ["parameter", "type", "default", "live", "meaning"]


def parameter_section(text: str) -> str:
    start = text.index("\n## Parameters\n")
    end = text.find("\n## ", start + 1)
    return text[start : end if end > 0 else len(text)]


def split_row(line: str) -> list[str]:
    """The cells of a markdown table row ('\\|' inside a cell is not a separator)."""
    return [cell.strip().replace("\\|", "|") for cell in re.split(r"(?<!\\)\|", line.strip())[1:-1]]


def readme_tables(text: str) -> dict[str, list[dict[str, str]]]:
    """{executable: [row as {column: cell}]} from the section's `### \\`name\\`` tables."""
    tables: dict[str, list[dict[str, str]]] = {}
    current: str | None = None
    header: list[str] | None = None
    for line in parameter_section(text).splitlines():
        heading = re.fullmatch(r"### `([\w]+)`", line.strip())
        if heading:
            current, header = heading.group(1), None
            tables[current] = []
        elif current and line.startswith("|"):
            cells = split_row(line)
            if header is None:
                header = cells
                assert header == TABLE_HEADER, f"{current}'s table has columns {header}, not {TABLE_HEADER}"
            elif not set(line) <= set("|-: "):
                tables[current].append(dict(zip(header, cells, strict=True)))
    return tables


def code(cell: str) -> str:
    assert cell.startswith("`") and cell.endswith("`"), f"{cell} is not in backticks"
    return cell[1:-1]


def parse_value(text: str) -> Any:
    """A value as written after `-p name:=` (true, 3, 0.01, [a, b], "" for the empty string)."""
    text = text.strip()
    if text == '""':
        return ""
    if text in ("true", "false"):
        return text == "true"
    if text.startswith("[") and text.endswith("]"):
        inner = text[1:-1].strip()
        return [parse_value(item) for item in inner.split(",")] if inner else []
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def test_the_readme_has_a_table_for_each_executable_with_parameters_and_no_other():
    tables = readme_tables(README.read_text())
    assert sorted(tables) == sorted(SCHEMAS)


def table_errors(executable: str, rows: list[dict[str, str]]) -> list[str]:
    """What the README's rows of `executable` get wrong against its schema, one line each."""
    specs = {spec.name: spec for spec in SCHEMAS[executable].all_parameters}
    written = [code(row["parameter"]) for row in rows]
    errors = [f"missing: {name}" for name in specs if name not in written]
    errors += [f"naming no parameter: {name}" for name in written if name not in specs]
    errors += [f"listed twice: {name}" for name in sorted(set(written)) if written.count(name) > 1]
    for row in rows:
        spec = specs.get(code(row["parameter"]))
        if spec is None:
            continue
        default = parse_value(code(row["default"]))
        if default != spec.default or (isinstance(spec.default, float) and not isinstance(default, float)):
            errors.append(f"{spec.name}: default {row['default']}, declared {spec.default!r}")
        if row["type"] != TYPE_NAMES[spec.type]:
            errors.append(f"{spec.name}: type {row['type']}, declared {TYPE_NAMES[spec.type]}")
        if row["live"] != ("no" if spec.read_only else "yes"):
            errors.append(f"{spec.name}: live {row['live']}, declared read_only={spec.read_only}")
        if not row["meaning"]:
            errors.append(f"{spec.name}: no meaning")
    return errors


@pytest.mark.parametrize("executable", sorted(SCHEMAS))
def test_the_readme_table_lists_every_parameter_with_its_type_default_and_liveness(executable):
    errors = table_errors(executable, readme_tables(README.read_text()).get(executable, []))
    assert not errors, f"README table of {executable}:\n" + "\n".join(errors)


def test_the_check_names_a_missing_row_an_unknown_row_and_a_wrong_default():
    text = README.read_text()
    row = next(line for line in text.splitlines() if line.startswith("| `convergence_tolerance` |"))
    doctored = text.replace(row, row.replace("convergence_tolerance", "convergence_tol"))
    doctored = doctored.replace("| `damping` | double | `0.001` |", "| `damping` | double | `0.01` |")
    errors = table_errors("kinematic_controller", readme_tables(doctored)["kinematic_controller"])
    assert sorted(errors) == [
        "damping: default `0.01`, declared 0.001",
        "missing: convergence_tolerance",
        "naming no parameter: convergence_tol",
    ]
    assert parse_value("[0.0, 1.5]") == [0.0, 1.5] and parse_value("1e-6") == 1e-6 and parse_value('""') == ""
    assert parse_value("[a, /tf]") == ["a", "/tf"] and parse_value("10") == 10 and parse_value("false") is False
