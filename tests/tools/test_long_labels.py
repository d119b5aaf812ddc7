#!/usr/bin/python3
"""Every LONG pattern of a fracture_add_test call names a test of that executable's sources.

A pattern that matches nothing (a test renamed, moved to another file) would leave the test in
the quick suite without a word: `LONG Suite.Test` is a GoogleTest filter, and a filter that
selects no test is no error. So each pattern is matched here against the TEST, TEST_F and
TEST_P names of the call's SOURCES (a TEST_P's name without its instantiation prefix and
parameter suffix), and the test fails naming the CMakeLists.txt, the pattern and the sources.
"""
import fnmatch
import pathlib
import re
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
CALL = re.compile(r"fracture_add_test\((.*?)\)", re.S)
TEST = re.compile(r"^\s*TEST(?:_F|_P)?\(\s*(\w+)\s*,\s*(\w+)\s*\)", re.M)
KEYWORDS = {"SOURCES", "LIBS", "LABELS", "LONG", "ONE_PROCESS"}


def sections(args):
    """fracture_add_test's arguments by keyword: {"SOURCES": [...], "LONG": [...], ...}."""
    words = re.sub(r"#[^\n]*", "", args).split()
    out, key = {"NAME": words[:1]}, None
    for w in words[1:]:
        if w in KEYWORDS:
            key = w
            out.setdefault(key, [])
        elif key:
            out[key].append(w.strip('"'))
    return out


def problems(tests_dir):
    found = []
    for cmake in sorted(tests_dir.rglob("CMakeLists.txt")):
        for call in CALL.finditer(cmake.read_text()):
            s = sections(call.group(1))
            if not s.get("LONG"):
                continue
            names = set()
            for src in s.get("SOURCES", []):
                text = (cmake.parent / src).read_text()
                names |= {f"{a}.{b}" for a, b in TEST.findall(text)}
            for pattern in s["LONG"]:
                if not any(fnmatch.fnmatchcase(n, pattern) for n in names):
                    found.append(f"{cmake.relative_to(tests_dir.parent)}: LONG {pattern} matches "
                                 f"no test of {', '.join(s.get('SOURCES', []))}")
    return found


def self_test(tmp):
    """The check itself: a pattern that matches passes, one that does not is named."""
    d = tmp / "tests" / "x"
    d.mkdir(parents=True)
    (d / "test_a.cpp").write_text("TEST(Suite, Slow) {}\nTEST_F(Fix, Other) {}\n")
    (d / "CMakeLists.txt").write_text(
        "fracture_add_test(test_a SOURCES test_a.cpp LIBS lib LABELS x\n"
        "                  LONG Suite.Slow Fix.Oth* Suite.Renamed)\n")
    got = problems(tmp / "tests")
    assert len(got) == 1 and "Suite.Renamed" in got[0], got


def main():
    import tempfile
    with tempfile.TemporaryDirectory() as t:
        self_test(pathlib.Path(t))
    found = problems(ROOT / "tests")
    for line in found:
        print(line, file=sys.stderr)
    if found:
        return 1
    print("long labels: every LONG pattern names a test of its executable")
    return 0


if __name__ == "__main__":
    sys.exit(main())
