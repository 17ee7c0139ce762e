#!/usr/bin/env python3
"""The layout rules of the source tree, checked on the #include lines of every C++ file.

The folders show the architecture (README, "Where things are"): base below everything, the engine
above it, printer and api beside each other, server and cli as the only front ends. A rule that only
lives in a README drifts; this script keeps it true. Each rule has a name, and every violation
names the file, the line and the rule:

  base-is-the-bottom    engine/base/ includes nothing of ours outside engine/base/
  engine-is-a-library   engine/ includes nothing of server/, printer/, api/ or cli/
  engine-layers         inside engine/, a folder includes only the folders below it (ENGINE_BELOW)
  api-is-types-only     api/ includes nothing of ours outside api/
  printer-below-fronts  printer/ includes nothing of server/, cli/ or api/
  only-fronts-on-top    nothing outside cli/ includes cli/; nothing outside server/ includes server/
  jobs-speak-no-http    server/jobs/ includes no Beast or Asio header and nothing of server/http/,
                        and names no HTTP status (http::status)
  detail-stays-inside   a header in X/detail/ is included only from X/ (and X's tests, the fuzz
                        targets and the benchmarks, which measure internals)
  includes-resolve      every quoted include names a file of the tree
  tests-mirror-sources  every folder under tests/engine, tests/printer, tests/server and tests/cli
                        mirrors a source folder (support/ folders hold shared test helpers)

  check_layout.py [ROOT]      check the tree at ROOT (default: this repository); exit 1 on a violation
  check_layout.py --self-test break each rule on purpose in a copy of the tree and check that the
                              violation is reported
"""

import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

SOURCE_ROOTS = ("engine", "printer", "server", "api", "cli")
CODE_SUFFIXES = (".h", ".cpp", ".in")
QUOTED_INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"')
ANGLE_INCLUDE = re.compile(r"^\s*#\s*include\s+<([^>]+)>")
HTTP_STATUS = re.compile(r"\bhttp::status\b")


# What each engine folder may include besides itself: the layers from base up to the pipeline and
# the previews of its results.
ENGINE_BELOW = {
    "base": set(),
    "io": {"base"},
    # Printer profiles: value types and their JSON, below everything that sizes or estimates;
    # their formats are the writers' (io/output_format.h).
    "printers": {"base", "io"},
    "geometry": {"base", "io", "printers"},
    "ao": {"base", "geometry"},
    "numerical": {"base", "geometry"},
    "shading": {"base", "geometry", "numerical"},
    "pipeline": {"base", "io", "geometry", "ao", "numerical", "shading", "printers"},
    "preview": {"base", "io", "geometry", "ao", "numerical", "shading", "pipeline"},
    "packing": {"base", "geometry", "printers"},
    # A build's files: parts read, packed, written with their pictures (CLI and server share it).
    "builds": {"base", "io", "geometry", "packing", "preview", "printers"},
    "calibration": {"base", "io", "geometry", "ao", "numerical", "shading"},
}


def code_files(root):
    """Every C++ file of the tree, as paths relative to root (build folders and the fuzz corpus
    excepted)."""
    files = []
    for top in SOURCE_ROOTS + ("tests",):
        for path in sorted((root / top).rglob("*")):
            if path.suffix in CODE_SUFFIXES and path.is_file() and "corpus" not in path.parts:
                files.append(path.relative_to(root))
    return files


def resolve(root, including, spelled):
    """Where a quoted include lands: beside the including file, then the include roots (the
    repository, tests/, and tests/server/ for the server suites), as the compiler searches."""
    bases = [root / including.parent, root, root / "tests"]
    if including.parts[:2] == ("tests", "server"):
        bases.append(root / "tests" / "server")
    for base in bases:
        candidate = (base / spelled).resolve()
        if candidate.is_file():
            try:
                return candidate.relative_to(root.resolve())
            except ValueError:
                return None
    # A generated header (engine/base/version.h from version.h.in) lives in the build tree.
    template = root / (spelled + ".in")
    if template.is_file():
        return Path(spelled)
    return None


def under(path, *folders):
    return any(path.parts[: len(Path(f).parts)] == Path(f).parts for f in folders)


def detail_owner(target):
    """For X/detail/y.h, the folder X whose internals it is."""
    parts = target.parts
    if "detail" not in parts:
        return None
    return Path(*parts[: parts.index("detail")])


def check_include(source, target, line_number, problems):
    def report(rule, what):
        problems.append(f"{source}:{line_number}: [{rule}] {what}")

    if under(source, "engine/base") and not under(target, "engine/base"):
        report("base-is-the-bottom", f"engine/base/ includes {target}")
    if under(source, "engine") and under(target, "server", "printer", "api", "cli"):
        report("engine-is-a-library", f"the engine includes {target}")
    if (under(source, "engine") and under(target, "engine") and len(source.parts) > 2
            and len(target.parts) > 2 and source.parts[1] != target.parts[1]):
        below = ENGINE_BELOW.get(source.parts[1])
        if below is None or target.parts[1] not in below:
            report("engine-layers", f"engine/{source.parts[1]}/ includes {target}, "
                   f"which is not below it")
    if under(source, "api") and not under(target, "api"):
        report("api-is-types-only", f"api/ includes {target}")
    if under(source, "printer") and under(target, "server", "cli", "api"):
        report("printer-below-fronts", f"printer/ includes {target}")
    if under(target, "cli") and not under(source, "cli", "tests"):
        report("only-fronts-on-top", f"{target} is the command line's, included from outside cli/")
    if under(target, "server") and not under(source, "server", "tests"):
        report("only-fronts-on-top", f"{target} is the server's, included from outside server/")
    if under(source, "server/jobs") and under(target, "server/http"):
        report("jobs-speak-no-http", f"server/jobs/ includes {target}")
    owner = detail_owner(target)
    if owner is not None and not under(source, owner, Path("tests") / owner, "tests/fuzz",
                                       "tests/benchmarks"):
        report("detail-stays-inside", f"{target} is internal to {owner}/")


def check_tree(root):
    root = Path(root)
    problems = []
    for source in code_files(root):
        text = (root / source).read_text(encoding="utf-8", errors="replace")
        for line_number, line in enumerate(text.splitlines(), start=1):
            quoted = QUOTED_INCLUDE.match(line)
            if quoted:
                target = resolve(root, source, quoted.group(1))
                if target is None:
                    problems.append(
                        f"{source}:{line_number}: [includes-resolve] "
                        f'"{quoted.group(1)}" is no file of the tree')
                else:
                    check_include(source, target, line_number, problems)
            angled = ANGLE_INCLUDE.match(line)
            if angled and under(source, "server/jobs") and angled.group(1).startswith(
                    ("boost/beast", "boost/asio")):
                problems.append(f"{source}:{line_number}: [jobs-speak-no-http] "
                                f"server/jobs/ includes <{angled.group(1)}>")
            if under(source, "server/jobs") and HTTP_STATUS.search(line.split("//")[0]):
                problems.append(f"{source}:{line_number}: [jobs-speak-no-http] "
                                "server/jobs/ names an HTTP status")
    for suite in ("tests/engine", "tests/printer", "tests/server", "tests/cli"):
        suite_dir = root / suite
        if not suite_dir.is_dir():
            continue
        for folder in sorted(p for p in suite_dir.rglob("*") if p.is_dir()):
            relative = folder.relative_to(root / "tests")
            if "support" in relative.parts:
                continue
            if not (root / relative).is_dir():
                problems.append(f"tests/{relative}/: [tests-mirror-sources] "
                                f"mirrors no source folder {relative}/")
    return problems


# One deliberate violation per rule: (rule, file to edit, line to add).
BREAKAGES = [
    ("base-is-the-bottom", "engine/base/errors.cpp", '#include "engine/io/mesh_reader.h"'),
    ("engine-is-a-library", "engine/geometry/prepare.cpp", '#include "printer/printer_config.h"'),
    ("engine-layers", "engine/shading/detail_score.h", '#include "engine/pipeline/enhance.h"'),
    ("engine-layers", "engine/io/mesh_reader.cpp", '#include "engine/ao/ray_scene.h"'),
    ("api-is-types-only", "api/job.cpp", '#include "engine/base/errors.h"'),
    ("printer-below-fronts", "printer/printer_config.cpp", '#include "api/job.h"'),
    ("only-fronts-on-top", "printer/printer_config.cpp", '#include "cli/arguments.h"'),
    ("only-fronts-on-top", "engine/pipeline/enhance.cpp", '#include "server/config.h"'),
    ("jobs-speak-no-http", "server/jobs/job_queue.cpp", "#include <boost/beast/http.hpp>"),
    ("jobs-speak-no-http", "server/jobs/job_queue.cpp", '#include "server/http/router.h"'),
    ("jobs-speak-no-http", "server/jobs/job_queue.cpp", "int s = int(http::status::not_found);"),
    ("detail-stays-inside", "engine/geometry/prepare.cpp", '#include "engine/io/detail/text_scanner.h"'),
    ("includes-resolve", "cli/main.cpp", '#include "engine/no_such_header.h"'),
]


def tracked_copy(root, destination):
    """A copy of the files git tracks (or of the whole tree outside a checkout)."""
    try:
        names = subprocess.run(["git", "-C", str(root), "ls-files"], check=True,
                               capture_output=True, text=True).stdout.split("\n")
    except (OSError, subprocess.CalledProcessError):
        names = [str(p.relative_to(root)) for p in root.rglob("*") if p.is_file()]
    for name in filter(None, names):
        source = root / name
        if source.is_file() and Path(name).parts[0] in SOURCE_ROOTS + ("tests",):
            target = destination / name
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(source, target)


def self_test(root):
    failures = []
    with tempfile.TemporaryDirectory(prefix="cs-layout-") as scratch:
        clean = Path(scratch) / "clean"
        tracked_copy(root, clean)
        # The tree's own state is the other test's business: here only what a breakage adds counts.
        before = set(check_tree(clean))
        for rule, file_name, line in BREAKAGES:
            broken = Path(scratch) / "broken"
            shutil.rmtree(broken, ignore_errors=True)
            shutil.copytree(clean, broken)
            edited = broken / file_name
            edited.write_text(edited.read_text(encoding="utf-8") + "\n" + line + "\n",
                              encoding="utf-8")
            added = set(check_tree(broken)) - before
            found = [p for p in added if f"[{rule}]" in p and p.startswith(file_name)]
            print(f"self-test {rule:22} {file_name}: {'caught' if found else 'MISSED'}")
            if not found:
                failures.append(f"{rule}: adding {line!r} to {file_name} was not reported")
        # A test folder that mirrors nothing.
        broken = Path(scratch) / "broken"
        shutil.rmtree(broken, ignore_errors=True)
        shutil.copytree(clean, broken)
        (broken / "tests/engine/widgets").mkdir()
        found = [p for p in set(check_tree(broken)) - before if "[tests-mirror-sources]" in p]
        print(f"self-test {'tests-mirror-sources':22} tests/engine/widgets: "
              f"{'caught' if found else 'MISSED'}")
        if not found:
            failures.append("tests-mirror-sources: tests/engine/widgets was not reported")
    for failure in failures:
        print("FAILED:", failure)
    print(f"{len(BREAKAGES) + 1 - len(failures)} passed, {len(failures)} failed")
    return 1 if failures else 0


def main(argv):
    repository = Path(__file__).resolve().parents[2]
    if argv[1:2] == ["--self-test"]:
        return self_test(repository)
    root = Path(argv[1]) if len(argv) > 1 else repository
    problems = check_tree(root)
    for problem in problems:
        print(problem)
    print(f"layout: {len(code_files(root))} files checked, {len(problems)} violations")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
