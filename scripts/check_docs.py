#!/usr/bin/env python3
"""The docs check of scripts/check_docs.sh (run that; it finds the trainer binary).

Checks, over README.md, ARCHITECTURE.md, docs/, patches/, runs-in-progress/ and every .md
under data/:
  1. every `scripts/...` and `data/...` path they name exists (a clip that
     scripts/setup-data.sh fetches counts when data/motions/SHA256SUMS lists it; a path with a
     placeholder such as <row>, ROW, N or * is not checked);
  2. every trainer subcommand and flag they name is accepted: the subcommand is listed by
     `trainer --help` and the flag appears in its `--help`;
  3. every embedded picture (![...](file)) exists and is not empty;
  4. every PNG under docs/ is 8-bit RGB or RGBA (no palette, no grey), not interlaced, and
     holds a real picture: its image data inflates to exactly height x (1 + width x
     channels) bytes of which at least 1% differ from the commonest byte (a single-colour
     image 200 px wide or wider has under 0.7%, filtered or not; the shipped figures and
     curves have 4-18%);
and, over every .md, .rs and .toml file under README.md, ARCHITECTURE.md, docs/, data/,
crates/ and runs-in-progress/: none of the lab-notebook wording ("session N", "this / last / next / earlier /
previous / each session", numbered attempts).

Usage: scripts/check_docs.py TRAINER_BINARY
Prints one line per problem (file:line: what) and exits 1 when there is any.
"""
import re
import struct
import subprocess
import sys
import zlib
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DOCS = [ROOT / "README.md", ROOT / "ARCHITECTURE.md"] + sorted((ROOT / "docs").rglob("*.md")) \
    + sorted((ROOT / "patches").rglob("*.md")) + sorted((ROOT / "data").rglob("*.md")) \
    + sorted((ROOT / "runs-in-progress").glob("*.md"))
WORDING_ROOTS = [ROOT / "README.md", ROOT / "ARCHITECTURE.md", ROOT / "docs", ROOT / "data", ROOT / "crates",
                 ROOT / "runs-in-progress"]
WORDING = re.compile(
    r"\bsessions? \d+|\b(this|last|next|earlier|previous|each) session\b"
    r"|\battempts? (no\.? ?)?\d+\b|\b(first|second|third|fourth) (attempt|try|round)\b",
    re.IGNORECASE,
)
PATH = re.compile(r"(?<![\w./-])((?:scripts|data)/[A-Za-z0-9_.<>*{}/-]*[A-Za-z0-9_>*}/])")
PICTURE = re.compile(r"!\[[^\]]*\]\(([^)\s]+)\)")
# A trainer command line: `trainer ...`, `-p trainer -- ...`, `target/release/trainer ...`.
COMMAND = re.compile(r"(?:-p trainer -- |target/(?:release|debug)/trainer\b|\$trainer\b|(?<![\w/-])(?<!--bin )(?<!-p )trainer\b)([^`\n]*)")
FLAG = re.compile(r"(?<![\w-])(--[a-z][a-z0-9-]*)")


def placeholder(path: str) -> bool:
    parts = path.rstrip("/").split("/")
    return any(c in path for c in "<>*{}") or any(re.fullmatch(r"[A-Z][A-Z_]*|N", p) for p in parts)


def fetched_clips() -> set:
    sums = ROOT / "data" / "motions" / "SHA256SUMS"
    if not sums.is_file():
        return set()
    return {"data/motions/" + line.split()[-1].lstrip("*") for line in sums.read_text().splitlines() if line.strip()}


def help_text(trainer: str, sub: str | None) -> str:
    args = [trainer] + ([sub] if sub else []) + ["--help"]
    out = subprocess.run(args, capture_output=True, text=True, check=False)
    if out.returncode != 0:
        raise SystemExit(f"check_docs: `{' '.join(args)}` failed: {out.stderr.strip()}")
    return out.stdout


def png_problem(path: Path) -> str | None:
    """What is wrong with the PNG at `path` under check 4, or None."""
    data = path.read_bytes()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        return "is not a PNG"
    pos, header, idat = 8, None, []
    while pos + 8 <= len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            header = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat.append(body)
        pos += 12 + length
    if header is None:
        return "has no IHDR"
    width, height, depth, colour, _, _, interlace = header
    channels = {2: 3, 6: 4}.get(colour)
    if channels is None or depth != 8:
        return f"is colour type {colour} at {depth} bits, not 8-bit RGB (2) or RGBA (6)"
    if interlace != 0:
        return "is interlaced"
    try:
        raw = zlib.decompress(b"".join(idat))
    except zlib.error as e:
        return f"has image data that does not inflate ({e})"
    if len(raw) != height * (1 + width * channels):
        return f"inflates to {len(raw)} bytes, not {height} x (1 + {width} x {channels})"
    commonest = max(Counter(raw).values())
    if 1 - commonest / len(raw) < 0.01:
        return f"holds no picture ({1 - commonest / len(raw):.2%} of its bytes differ from the commonest)"
    return None


def main() -> int:
    if len(sys.argv) != 2:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    trainer = sys.argv[1]
    main_help = help_text(trainer, None)
    subcommands = set(re.findall(r"^  ([a-z][a-z-]+)  ", main_help, re.MULTILINE)) - {"help"}
    helps = {None: main_help}
    for sub in subcommands:
        helps[sub] = help_text(trainer, sub)
    clips = fetched_clips()
    problems = []

    for doc in DOCS:
        rel = doc.relative_to(ROOT)
        for lineno, line in enumerate(doc.read_text().splitlines(), 1):
            for m in PATH.finditer(line):
                p = m.group(1).rstrip(".")
                if placeholder(p) or (ROOT / p).exists() or p.rstrip("/") in clips:
                    continue
                problems.append(f"{rel}:{lineno}: names {p}, which does not exist")
            for m in PICTURE.finditer(line):
                target = m.group(1)
                if re.match(r"[a-z]+://", target):
                    continue
                f = (doc.parent / target).resolve()
                if not f.is_file() or f.stat().st_size == 0:
                    problems.append(f"{rel}:{lineno}: embeds {target}, which is missing or empty")
            for m in COMMAND.finditer(line):
                words = m.group(1).split()
                sub = next((w for w in words if not w.startswith("-")), None)
                sub = sub if sub in subcommands else None
                for flag in FLAG.findall(m.group(1)):
                    if flag in ("--", "--help"):
                        continue
                    if not re.search(r"(?<![\w-])" + re.escape(flag) + r"(?![\w-])", helps[sub]):
                        where = f"trainer {sub}" if sub else "trainer"
                        problems.append(f"{rel}:{lineno}: `{where}` has no flag {flag}")

    for png in sorted((ROOT / "docs").rglob("*.png")):
        why = png_problem(png)
        if why:
            problems.append(f"{png.relative_to(ROOT)}: {why}")

    for root in WORDING_ROOTS:
        files = [root] if root.is_file() else [f for f in root.rglob("*") if f.suffix in (".md", ".rs", ".toml")]
        for f in sorted(files):
            for lineno, line in enumerate(f.read_text(errors="replace").splitlines(), 1):
                m = WORDING.search(line)
                if m:
                    problems.append(f"{f.relative_to(ROOT)}:{lineno}: lab-notebook wording \"{m.group(0)}\"")

    for p in problems:
        print(p)
    print(f"check_docs: {len(DOCS)} docs, {len(problems)} problem(s)")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
