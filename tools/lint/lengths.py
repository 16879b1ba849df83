#!/usr/bin/env python3
"""Lists the functions over 80 lines and the source files over 600 lines in common/ and
services/*/core (issue 33: small named steps, no length moved into headers).

Functions come from universal-ctags (kind f, with its `end:` field); a lambda is counted in the
function that holds it. Exits 1 when a function or file is over and not in the exception list
(tools/lint/lengths_exceptions.txt, each entry with why), or when an entry there is no longer
over (so the list only shrinks). `--top N` prints the N longest functions as well.
"""
import argparse
import pathlib
import shutil
import subprocess
import sys

MAX_FUNCTION_LINES = 80
MAX_FILE_LINES = 600
SUFFIXES = (".cpp", ".hpp", ".h", ".cc", ".c")


def source_files(root):
    dirs = [root / "common"] + sorted(p for p in (root / "services").glob("*/core") if p.is_dir())
    return sorted(p for d in dirs for p in d.rglob("*") if p.suffix in SUFFIXES and p.is_file())


def functions(root, files):
    """(lines, path, qualified name, first line) for every function ctags finds."""
    # Debian's universal-ctags installs ctags-universal; /usr/bin/ctags is only an alternative.
    ctags = shutil.which("ctags-universal") or shutil.which("ctags")
    if ctags is None:
        sys.exit("lengths.py: universal-ctags is not installed (deploy/install_deps.sh installs it)")
    cmd = [ctags, "-f", "-", "--language-force=C++", "--c++-kinds=f", "--fields=+ne"]
    cmd += [str(f.relative_to(root)) for f in files]
    out = subprocess.run(cmd, cwd=root, capture_output=True, text=True, check=True).stdout
    found = []
    for line in out.splitlines():
        parts = line.split("\t")
        fields = dict(p.split(":", 1) for p in parts[3:] if ":" in p)
        name, path = parts[0], parts[1]
        if name.startswith("__anon") and "function" in fields:
            continue  # a lambda: its lines are its enclosing function's
        if "line" not in fields or "end" not in fields:
            continue  # a declaration, not a definition
        scope = next((fields[k] for k in ("class", "struct", "namespace", "function") if k in fields), "")
        # Anonymous namespaces carry a per-file hash: drop it so the name is stable.
        scope = "::".join(s for s in scope.split("::") if not s.startswith("__anon"))
        qualified = f"{scope}::{name}" if scope else name
        start, end = int(fields["line"]), int(fields["end"])
        found.append((end - start + 1, path, qualified, start))
    return found


def load_exceptions(path):
    """{(path, name): why} from lines `<path> <name or *file*> <why>`; # starts a comment."""
    entries = {}
    for n, raw in enumerate(path.read_text().splitlines(), 1):
        text = raw.strip()
        if not text or text.startswith("#"):
            continue
        parts = text.split(None, 2)
        if len(parts) < 3:
            sys.exit(f"{path}:{n}: expected '<path> <function or *file*> <why>', got '{text}'")
        entries[(parts[0], parts[1])] = parts[2]
    return entries


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--root", type=pathlib.Path, default=pathlib.Path(__file__).resolve().parents[2])
    parser.add_argument("--exceptions", type=pathlib.Path)
    parser.add_argument("--top", type=int, default=0, help="also print the N longest functions")
    args = parser.parse_args()
    root = args.root.resolve()
    exceptions = load_exceptions(args.exceptions or root / "tools/lint/lengths_exceptions.txt")

    files = source_files(root)
    funcs = functions(root, files)
    over = [(n, p, q, s) for n, p, q, s in funcs if n > MAX_FUNCTION_LINES]
    long_files = []
    for f in files:
        with open(f, "rb") as fh:
            n = sum(1 for _ in fh)
        if n > MAX_FILE_LINES:
            long_files.append((n, str(f.relative_to(root))))

    failures, seen = [], set()
    for n, p, q, s in sorted(over, reverse=True):
        seen.add((p, q))
        tag = "excepted" if (p, q) in exceptions else "OVER"
        if tag == "OVER":
            failures.append(f"{p}:{s}: {q} is {n} lines (limit {MAX_FUNCTION_LINES})")
        print(f"{tag:8} {n:4} lines  {p}:{s}  {q}")
    for n, p in long_files:
        seen.add((p, "*file*"))
        tag = "excepted" if (p, "*file*") in exceptions else "OVER"
        if tag == "OVER":
            failures.append(f"{p}: {n} lines (limit {MAX_FILE_LINES})")
        print(f"{tag:8} {n:4} lines  {p}  (file)")
    for p, q in sorted(set(exceptions) - seen):
        failures.append(f"exception no longer needed (remove it): {p} {q}")
    if args.top:
        print(f"longest {args.top} functions:")
        for n, p, q, s in sorted(funcs, reverse=True)[: args.top]:
            print(f"  {n:4} lines  {p}:{s}  {q}")
    print(f"{len(funcs)} functions in {len(files)} files; {len(over)} over {MAX_FUNCTION_LINES} lines, "
          f"{len(long_files)} files over {MAX_FILE_LINES}, {len(exceptions)} exceptions")
    for f in failures:
        print(f"lengths.py: {f}", file=sys.stderr)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
