"""Run the fenced code blocks of README.md and docs/*.md (tests/test_docs.py).

Each Markdown file runs in a scratch directory of its own: a copy of the repository's
tracked files (without tests/ and docs/figures/) and `.venv` pointing at this Python's
environment. Its blocks run in order, so a file a block writes is there for the next one.

What a block is, by its language and an optional directive: an HTML comment on the line
just above the fence, `<!-- test: KEY[=VALUE] ... -->`.

| block | what the test does |
|---|---|
| `sh` | runs it with bash -e (the venv's `bin` first on PATH); `pip install` and `python -m venv` lines are not run |
| `python` | runs it as a script with this Python |
| `text` after `sh` or `python` | the stdout of that block, line by line (`...` alone on a line: any lines; `...` inside a line: any text) |
| `file=NAME` (any language) | writes the block to NAME, runs nothing |
| `c` with `prototypes=SCENE` | `NAME`/`NAME_` replaced by the scene's prefix, every prototype and `#define` compiled after the scene's header (a prototype or a macro that differs from the header is an error) |
| `excerpt=PATH` (any language) | every line, `...` lines left out, appears in PATH in this order (spaces normalised) |
| | (`excerpt`, `compile` and `prototypes` read the repository's copy, whatever the directory) |
| `c` with `compile=SCENE` | compiled as a file of its own against the scene's header (`-Werror`); with a `main`, linked with the scene's C and the runtime and run (a `text` block after it: its stdout) |
| `toml` with `scene` | written to a file, `contactgen check` passes on it; `merge=PATH`: appended to the scene PATH first |
| `text` with `help=COMMAND` | every `--option` of the block is an option of `COMMAND --help` |
| `dir=NAME` | this block and the next ones run in NAME, a new empty directory beside the copy (`dir=.`: the copy again) |
| `slow` | the file's test is marked slow |

A block without a language, or one that is none of these, fails the test: every block runs.
"""

import os
import re
import shutil
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
FENCE = re.compile(r"^```(\S*)[ \t]*\n(.*?)^```[ \t]*$", re.M | re.S)
DIRECTIVE = re.compile(r"<!--\s*test:((?:(?!-->).)*)-->[ \t]*\n\Z", re.S)
INSTALL = re.compile(r"^\s*(python3? -m venv|pip install)\b")
CC = os.environ.get("CC") or "cc"


@dataclass
class Block:
    path: Path
    line: int
    lang: str
    body: str
    opts: dict = field(default_factory=dict)

    @property
    def where(self):
        p = self.path.relative_to(ROOT) if self.path.is_relative_to(ROOT) else self.path
        return f"{p}:{self.line}"


def markdown_files():
    return [ROOT / "README.md"] + sorted((ROOT / "docs").glob("*.md"))


def parse(path):
    """The fenced blocks of a Markdown file, with their directives."""
    text = path.read_text()
    out = []
    for m in FENCE.finditer(text):
        before = text[: m.start()]
        opts = {}
        d = DIRECTIVE.search(before)
        if d:
            for tok in d.group(1).split():
                k, _, v = tok.partition("=")
                opts[k] = v or True
        out.append(Block(path, before.count("\n") + 1, m.group(1), m.group(2), opts))
    return out


def scratch(tmp):
    """A copy of the tracked files (no tests/, no docs/figures/) and .venv -> this environment."""
    files = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True).stdout
    for name in files.decode().split("\0"):
        if not name or name.startswith(("tests/", "docs/figures/")) or not (ROOT / name).is_file():
            continue
        dst = tmp / name
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / name, dst)
    tmp.mkdir(exist_ok=True)
    (tmp / ".venv").symlink_to(Path(sys.prefix))
    return tmp


def environment():
    env = dict(os.environ)
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    env["MPLBACKEND"] = "Agg"
    env.pop("PYTHONPATH", None)
    return env


def _run(b, argv, cwd, env, timeout=900):
    r = subprocess.run(argv, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert r.returncode == 0, (
        f"{b.where}: the {b.lang} block failed ({r.returncode}):\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}"
    )
    return r.stdout


def run_sh(b, cwd, env):
    lines = [ln for ln in b.body.splitlines() if not INSTALL.match(ln)]
    return _run(b, ["bash", "-e", "-o", "pipefail", "-c", "\n".join(lines)], cwd, env)


def run_python(b, cwd, env, python=sys.executable):
    f = cwd / f"_doc_block_{b.line}.py"
    f.write_text(b.body)
    return _run(b, [str(python), f.name], cwd, env)


def _line_pattern(ln):
    return re.compile("^" + ".*".join(re.escape(p) for p in ln.split("...")) + "$")


def match_output(b, got):
    """The text block against the output, line by line, `...` as a wildcard."""
    want = [ln.rstrip() for ln in b.body.strip("\n").splitlines()]
    have = [ln.rstrip() for ln in got.strip("\n").splitlines()]
    i = 0
    for k, w in enumerate(want):
        if w.strip() == "...":
            nxt = want[k + 1] if k + 1 < len(want) else None
            if nxt is None:
                return
            pat = _line_pattern(nxt)
            while i < len(have) and not pat.match(have[i]):
                i += 1
            continue
        assert i < len(have), f"{b.where}: the output ends before {w!r}; it was:\n{got}"
        assert _line_pattern(w).match(have[i]), f"{b.where}: expected {w!r}, got {have[i]!r}; the output:\n{got}"
        i += 1
    assert i == len(have), f"{b.where}: the output goes on after the block's last line: {have[i:]}"


def _norm(s):
    return " ".join(s.split())


def check_excerpt(b, cwd):
    src = (cwd / b.opts["excerpt"]).read_text().splitlines()
    lines = [_norm(x) for x in src]
    j = 0
    for ln in b.body.splitlines():
        n = _norm(ln)
        if not n or "..." in n:
            continue
        while j < len(lines) and n not in lines[j]:
            j += 1
        assert j < len(lines), f"{b.where}: {ln.strip()!r} is not in {b.opts['excerpt']} (in this order)"
        j += 1


def _statements(body):
    """Function prototypes, function-pointer typedefs and #define lines of a C block (no comments)."""
    text = re.sub(r"/\*.*?\*/", " ", body, flags=re.S)
    defines = [ln.strip() for ln in text.splitlines() if ln.strip().startswith("#define")]
    text = "\n".join(ln for ln in text.splitlines() if not ln.strip().startswith("#"))
    proto = re.compile(r"^(?:const\s+)?\w+\s+(?:\**\w+|\w+\s*\(\*\w+\))\s*\([^;{}]*\)$")
    protos = [_norm(c) + ";" for c in text.split(";") if proto.match(_norm(c))]
    return defines, protos


def check_prototypes(b, cwd, env):
    scene = b.opts["prototypes"]
    body = re.sub(r"\bNAME_(?=[A-Z])", f"{scene.upper()}_", b.body)  # NAME_NQ: a macro
    body = re.sub(r"\bNAME_", f"{scene}_", body)
    defines, protos = _statements(body)
    assert protos or defines, f"{b.where}: a prototypes block with no prototype"
    head = [f'#include "{scene}.h"'] if (cwd / "generated" / scene).is_dir() else []
    src = cwd / f"_doc_block_{b.line}.c"
    src.write_text(
        "\n".join(head + ['#include "cc_track.h"', '#include "cc_robust.h"', '#include "cc_ik.h"'] + defines + protos)
        + "\n"
    )
    # C11: a typedef repeated with the same type is allowed there, with another type it is an error
    _run(
        b,
        [
            CC,
            "-std=c11",
            "-Wall",
            "-Wextra",
            "-pedantic",
            "-Werror",
            "-fsyntax-only",
            "-Iruntime",
            f"-Igenerated/{scene}",
            src.name,
        ],
        cwd,
        env,
    )
    return len(protos) + len(defines)


def compile_c(b, cwd, env):
    """The block as a translation unit against generated/SCENE; run when it has a main (its stdout)."""
    scene = b.opts["compile"]
    src = cwd / f"_doc_block_{b.line}.c"
    src.write_text(b.body)
    flags = ["-std=c99", "-Wall", "-Wextra", "-pedantic", "-Werror", "-Iruntime", f"-Igenerated/{scene}"]
    if scene.endswith("_f32"):  # the float twin: its .c includes the double scene's
        flags += ["-DCC_SINGLE", f"-Igenerated/{scene[:-4]}"]
    if not re.search(r"^int main\b", b.body, re.M):
        _run(b, [CC] + flags + ["-c", src.name, "-o", src.with_suffix(".o").name], cwd, env)
        return None
    runtime = sorted(str(p.relative_to(cwd)) for p in (cwd / "runtime").glob("cc_*.c"))
    exe = src.with_suffix("")
    _run(b, [CC] + flags + [src.name, f"generated/{scene}/{scene}.c"] + runtime + ["-lm", "-o", exe.name], cwd, env)
    return _run(b, [f"./{exe.name}"], cwd, env)


def check_scene(b, cwd, env):
    text = b.body
    if "merge" in b.opts:
        text = (cwd / b.opts["merge"]).read_text() + "\n" + text
    f = cwd / f"_doc_block_{b.line}.toml"
    f.write_text(text)
    _run(b, [sys.executable, "-m", "contactgen", "check", f.name], cwd, env)


def check_help(b, cwd, env):
    cmd = b.opts["help"].replace("+", " ").split()
    out = _run(b, [sys.executable, "-m", "contactgen"] + cmd[1:] + ["--help"], cwd, env)
    known = set(re.findall(r"(--[\w-]+)", out))
    used = set(re.findall(r"(--[\w-]+)", b.body))
    assert used, f"{b.where}: a help block that names no option"
    assert not used - known, f"{b.where}: not options of `{' '.join(cmd)}`: {sorted(used - known)}"


def run_file(path, tmp):
    """Every block of one Markdown file; returns the number of blocks run."""
    blocks = parse(path)
    repo = scratch(tmp / "repo")
    run_blocks(blocks, repo, repo, environment())
    return len(blocks)


def section_blocks(path, title):
    """The blocks of the section `title` (a Markdown heading line) of a file."""
    text = path.read_text()
    assert f"\n{title}\n" in text, f"{path.name} has no section {title!r}"
    start = text.index(f"\n{title}\n")
    level = title.split()[0]
    m = re.compile(rf"^#{{1,{len(level)}}} ", re.M).search(text, start + len(title) + 2)
    lo, hi = text[:start].count("\n") + 1, text[: m.start()].count("\n") + 1 if m else 10**9
    return [b for b in parse(path) if lo <= b.line <= hi]


def run_blocks(blocks, repo, cwd, env, python=sys.executable, base=None):
    """Run blocks in order: repo is the copy excerpts and C read, cwd the directory to start in,
    base where `dir=NAME` directories are made (default: beside repo), python the interpreter
    of the python blocks."""
    base = base or repo.parent
    last = None  # (block, stdout) of the last sh/python block
    for b in blocks:
        o = b.opts
        if "dir" in o:
            cwd = repo if o["dir"] == "." else base / o["dir"]
            cwd.mkdir(exist_ok=True)
        if "file" in o:
            (cwd / o["file"]).parent.mkdir(parents=True, exist_ok=True)
            (cwd / o["file"]).write_text(b.body)
        elif "excerpt" in o:
            check_excerpt(b, repo)
        elif b.lang == "c" and "compile" in o:
            out = compile_c(b, repo, env)
            if out is not None:
                last = (b, out)
                continue
        elif b.lang == "c" and "prototypes" in o:
            check_prototypes(b, repo, env)
        elif b.lang == "toml" and "scene" in o:
            check_scene(b, cwd, env)
        elif b.lang == "text" and "help" in o:
            check_help(b, cwd, env)
        elif b.lang == "sh":
            last = (b, run_sh(b, cwd, env))
            continue
        elif b.lang == "python":
            last = (b, run_python(b, cwd, env, python))
            continue
        elif b.lang == "text":
            assert last is not None, f"{b.where}: a text block that follows no command"
            match_output(b, last[1])
        else:
            raise AssertionError(
                f"{b.where}: a ```{b.lang} block with no test: give it a directive (tests/docblocks.py)"
            )
        last = None
