"""The layers' import rules, read from every module's source (ast), imports inside functions too.

The layers, bottom up (README, "Architecture"):
- control_core: pure math; imports no rclpy, no message package (`*_msgs`, `*_interfaces`),
  and none of the package's other layers;
- ros_adapters: messages and node support; imports control_core alone among the package's own;
- node packages (robot_sim, kinematic_controller, task_publishers, and any later top-level
  package that is not one of the others): control_core, ros_adapters and their own modules,
  never another node package nor graph_tools;
- graph_tools: tools on top; may import any layer below.
test/ and benchmarks/ sit outside the rules (they exercise every layer).
"""

from __future__ import annotations

import ast
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
GROUND, ADAPTERS, TOOLS = "control_core", "ros_adapters", "graph_tools"
OUTSIDE_THE_RULES = {"test", "benchmarks", "interfaces", "config", "resource", "build", "install", "log"}
MESSAGE_SUFFIXES = ("_msgs", "_interfaces")


@dataclass(frozen=True)
class Violation:
    module: str
    imported: str
    line: int
    rule: str

    def __str__(self) -> str:
        return f"{self.module}:{self.line} imports {self.imported}: {self.rule}"


def our_packages(root: Path) -> set[str]:
    """The top-level Python packages of the tree (folders with an __init__.py) under the rules."""
    return {
        path.parent.name
        for path in root.glob("*/__init__.py")
        if path.parent.name not in OUTSIDE_THE_RULES and not path.parent.name.startswith(".")
    }


def imported_names(source: str, module: str, is_package: bool) -> list[tuple[str, int]]:
    """(absolute module name, line) of every import statement in `source`, at any depth."""
    names = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            names += [(alias.name, node.lineno) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: from the module's own package, `level` steps up
                parts = module.split(".")
                base = parts if is_package else parts[:-1]
                base = base[: len(base) - (node.level - 1)]
                names.append((".".join(base + ([node.module] if node.module else [])), node.lineno))
            else:
                names.append((node.module or "", node.lineno))
    return names


def rule_broken(importer: str, imported: str, ours: set[str]) -> str | None:
    """The rule `importer`'s top-level package breaks by importing `imported`, or None."""
    top = imported.split(".")[0]
    node_packages = ours - {GROUND, ADAPTERS, TOOLS}
    if importer == GROUND:
        if top == "rclpy" or top.endswith(MESSAGE_SUFFIXES):
            return "control_core imports no rclpy and no message package"
        if top in ours and top != GROUND:
            return "control_core imports none of the layers above it"
    elif importer == ADAPTERS:
        if top in ours and top not in (GROUND, ADAPTERS):
            return "ros_adapters imports only control_core among the package's own"
    elif importer in node_packages:
        if top == TOOLS:
            return "a node package never imports graph_tools"
        if top in node_packages and top != importer:
            return "a node package never imports another node package"
    return None


def violations(root: Path) -> list[Violation]:
    ours = our_packages(root)
    found = []
    for package in sorted(ours):
        for path in sorted((root / package).rglob("*.py")):
            relative = path.relative_to(root).with_suffix("")
            is_package = relative.name == "__init__"
            module = ".".join(relative.parts[:-1] if is_package else relative.parts)
            for imported, line in imported_names(path.read_text(), module, is_package):
                rule = rule_broken(package, imported, ours)
                if rule:
                    found.append(Violation(str(path.relative_to(root)), imported, line, rule))
    return found


def test_every_module_imports_only_downward():
    assert our_packages(ROOT) >= {GROUND, ADAPTERS, TOOLS, "robot_sim", "kinematic_controller", "task_publishers"}
    found = violations(ROOT)
    assert not found, "import rules broken:\n" + "\n".join(map(str, found))


def _tree(tmp_path: Path, modules: dict[str, str]) -> Path:
    for name, source in modules.items():
        path = tmp_path / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(source)
    for folder in {p.parent for p in tmp_path.rglob("*.py")}:
        (folder / "__init__.py").touch()
    return tmp_path


@pytest.mark.parametrize(
    ("module", "source", "rule"),
    [
        ("control_core/math.py", "import rclpy\n", "no rclpy"),
        ("control_core/math.py", "from sensor_msgs.msg import JointState\n", "no message package"),
        ("control_core/math.py", "from rcl_interfaces.msg import Log\n", "no message package"),
        ("control_core/math.py", "def f():\n    from ros_adapters import node_support\n", "none of the layers"),
        ("control_core/math.py", "def f():\n    import arm_node.node\n", "none of the layers"),
        ("control_core/sub/math.py", "from ...graph_tools import demo\n", "none of the layers"),
        ("ros_adapters/messages.py", "import robot_sim.node\n", "only control_core"),
        ("ros_adapters/messages.py", "from graph_tools.recording import bags\n", "only control_core"),
        ("robot_sim/node.py", "from kinematic_controller.node import X\n", "another node package"),
        ("robot_sim/node.py", "def main():\n    import arm_node\n", "another node package"),
        ("arm_node/node.py", "from graph_tools.demo import main\n", "never imports graph_tools"),
    ],
)
def test_a_broken_rule_is_reported_with_module_import_and_rule(tmp_path, module, source, rule):
    fine = {
        "control_core/model.py": "import numpy\nfrom control_core import math\nfrom . import math\n",
        "ros_adapters/messages.py": "import rclpy\nfrom sensor_msgs.msg import JointState\nimport control_core\n",
        "robot_sim/node.py": "from control_core import model\nfrom ros_adapters import messages\nfrom . import node\n",
        "arm_node/node.py": "import ros_adapters.messages\nfrom arm_node import node\n",
        "graph_tools/demo.py": "import robot_sim.node\nimport kinematic_controller\nimport control_core\n",
        "kinematic_controller/node.py": "import control_core\n",
        "test/test_x.py": "import graph_tools\nimport robot_sim\n",
    }
    root = _tree(tmp_path, fine)
    assert violations(root) == []
    _tree(tmp_path, {module: source})
    found = violations(root)
    assert len(found) == 1, found
    assert found[0].module == module and rule in found[0].rule, found[0]
    assert str(found[0]).startswith(f"{module}:")
