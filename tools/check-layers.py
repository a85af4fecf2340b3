#!/usr/bin/env python3
"""check-layers.py: the layering rule of gazestab, checked over include lines and the CMake link graph.

  hal/      includes only hal/
  drivers/  includes only drivers/ and hal/
  src/      the control path (common, robot, kinematics, estimation, stabilization, loop)
            includes nothing of the simulated world (src/sim), the app or the TOML loader (src/config)
  every library defined under hal/, drivers/ or src/, except the loader (src/config) and the
  app (src/app), links neither toml++ nor the loader, and links nothing from a layer above it.

Usage:
  tools/check-layers.py [--root DIR] [--graph FILE.dot]    check; exit 1 naming each violation
  tools/check-layers.py --stats [--root DIR]               lines per layer, include arrows, longest functions
The graph comes from `cmake -S DIR -B BUILD --graphviz=FILE.dot`.
"""
import argparse
import collections
import pathlib
import re
import sys

kLayers = ("hal", "drivers", "src")
kRank = {"hal": 0, "drivers": 1, "src": 2, "tools": 3, "tests": 3}
kControlPath = {"common", "robot", "kinematics", "estimation", "stabilization", "loop"}
kOffControlPath = {"sim", "identification", "app", "config"}
kAboveCore = {"src/config", "src/app"}  # may link the TOML loader
kTomlTargets = {"tomlplusplus::tomlplusplus", "gazestab_config"}
kSources = (".hpp", ".cpp", ".h", ".c")
kInclude = re.compile(r'^\s*#\s*include\s+"([^"]+)"')


def source_files(root, tops):
    for top in tops:
        for path in sorted((root / top).rglob("*")):
            if path.suffix in kSources and path.is_file():
                yield path


def module_of(root, path):
    """('src', 'loop') for src/loop/controller.cpp."""
    parts = path.relative_to(root).parts
    return parts[0], (parts[1] if len(parts) > 2 else "")


def resolve(root, path, name):
    """Where a quoted include lands: the including file's folder first, then each layer's root."""
    for base in (path.parent, *(root / top for top in kLayers), root / "tools" / "common"):
        candidate = base / name
        if candidate.is_file():
            return candidate.resolve()
    return None


def include_edges(root, tops=kLayers):
    for path in source_files(root, tops):
        for number, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
            match = kInclude.match(line)
            if match:
                target = resolve(root, path, match.group(1))
                if target is not None and root.resolve() in target.parents:
                    yield path, number, target


def include_violation(root, path, target):
    (top, module), (to_top, to_module) = module_of(root, path), module_of(root, target.resolve())
    if kRank[to_top] > kRank[top]:
        return f"{top}/ must not include {to_top}/"
    if top == "src" and module in kControlPath and to_top == "src" and to_module in kOffControlPath:
        return f"the control path (src/{module}) must not include src/{to_module}"
    return None


def check_includes(root):
    problems = []
    for path, number, target in include_edges(root):
        why = include_violation(root, path, target)
        if why:
            rel, to = path.relative_to(root), target.relative_to(root.resolve())
            problems.append(f"{rel}:{number}: includes {to}: {why}")
    return problems


def defined_targets(root):
    """target name -> folder ('src/loop') of the CMakeLists.txt that defines it."""
    targets = {}
    pattern = re.compile(r"add_library\(\s*([A-Za-z0-9_:.-]+)")
    for top in kLayers:
        for cmake in sorted((root / top).rglob("CMakeLists.txt")):
            folder = "/".join(cmake.parent.relative_to(root).parts[:2])
            for name in pattern.findall(cmake.read_text()):
                targets[name] = folder
    return targets


def read_graph(dot_file):
    """Link edges target -> dependency, by name, from CMake's graphviz output."""
    labels, edges = {}, collections.defaultdict(set)
    for line in pathlib.Path(dot_file).read_text().splitlines():
        node = re.match(r'\s*"(node\d+)"\s*\[\s*label\s*=\s*"([^"]+)"', line)
        if node:
            labels[node.group(1)] = node.group(2)
        edge = re.match(r'\s*"(node\d+)"\s*->\s*"(node\d+)"', line)
        if edge:
            edges[edge.group(1)].add(edge.group(2))
    return {labels[a]: {labels[b] for b in bs} for a, bs in edges.items() if a in labels}


def reachable(graph, start):
    seen, todo = set(), [start]
    while todo:
        for dep in graph.get(todo.pop(), ()):
            if dep not in seen:
                seen.add(dep)
                todo.append(dep)
    return seen


def check_links(root, dot_file):
    targets, graph = defined_targets(root), read_graph(dot_file)
    problems = []
    for name, folder in sorted(targets.items()):
        deps = reachable(graph, name)
        if folder not in kAboveCore:
            for dep in sorted(deps & kTomlTargets):
                problems.append(f"{name} ({folder}) links {dep}: only src/app and the tools may")
        for dep in sorted(d for d in deps if d in targets):
            if kRank[targets[dep].split("/")[0]] > kRank[folder.split("/")[0]]:
                problems.append(f"{name} ({folder}) links {dep} ({targets[dep]}), a layer above it")
    return problems


def longest_functions(root, count):
    """Function bodies by line count: a definition starts at column 0 and ends at a '}' there."""
    found = []
    for path in source_files(root, kLayers + ("tools",)):
        if path.suffix != ".cpp":
            continue
        start = None
        for number, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
            if start is None and re.match(r"^[A-Za-z][^;]*\(", line) and not line.startswith("namespace"):
                start, signature = number, line
            elif start is not None and line.startswith("}"):
                found.append((number - start + 1, f"{path.relative_to(root)}:{start}", signature))
                start = None
    return sorted(found, reverse=True)[:count]


def print_stats(root):
    lines = collections.Counter()
    for path in source_files(root, kLayers + ("tools", "tests")):
        top, module = module_of(root, path)
        lines[f"{top}/{module}" if top in kLayers else top] += len(path.read_text(errors="replace").splitlines())
    print("## lines of C++ per layer")
    for key in sorted(lines, key=lambda k: (kRank[k.split("/")[0]], k)):
        print(f"{lines[key]:7d}  {key}")
    arrows = collections.Counter()
    for path, _, target in include_edges(root):
        (top, module), (to_top, to_module) = module_of(root, path), module_of(root, target)
        if (top, module) != (to_top, to_module):
            arrows[(f"{top}/{module}", f"{to_top}/{to_module}")] += 1
    print(f"## include arrows between modules ({len(arrows)} distinct, {sum(arrows.values())} lines)")
    for (a, b), n in sorted(arrows.items()):
        print(f"{n:4d}  {a} -> {b}")
    print("## longest functions (lines)")
    for length, where, signature in longest_functions(root, 12):
        print(f"{length:4d}  {where}  {signature.strip()[:80]}")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--root", type=pathlib.Path, default=pathlib.Path(__file__).resolve().parent.parent)
    parser.add_argument("--graph", help="CMake --graphviz output to check the link graph")
    parser.add_argument("--stats", action="store_true")
    args = parser.parse_args()
    if args.stats:
        print_stats(args.root)
        return 0
    problems = check_includes(args.root) + (check_links(args.root, args.graph) if args.graph else [])
    for problem in problems:
        print(f"check-layers: {problem}", file=sys.stderr)
    what = "include lines and link graph" if args.graph else "include lines"
    print(f"check-layers: {what}: {len(problems)} violation(s)", file=sys.stderr)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
