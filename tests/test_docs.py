"""Every fenced code block of README.md and docs/*.md runs (tests/docblocks.py says how)."""

import pytest

from docblocks import markdown_files, parse, run_file


def _param(path):
    slow = any("slow" in b.opts for b in parse(path))
    return pytest.param(path, id=path.name, marks=[pytest.mark.slow] if slow else [])


@pytest.mark.parametrize("path", [_param(p) for p in markdown_files()])
def test_every_block_of_the_file_runs(path, tmp_path):
    n = run_file(path, tmp_path)
    print(f"{path.name}: {n} blocks run")


def test_every_block_has_a_language():
    bare = [b.where for p in markdown_files() for b in parse(p) if not b.lang]
    assert not bare, f"blocks with no language (say what they are: sh, python, c, toml, text...): {bare}"


BROKEN = {
    "an output that differs": "```sh\necho 1\n```\n\n```text\n2\n```\n",
    "an output that goes on": "```sh\nprintf '1\\n2\\n'\n```\n\n```text\n1\n```\n",
    "a command that fails": "```sh\nfalse\n```\n",
    "a Python block that raises": "```python\nraise SystemExit(3)\n```\n",
    "an excerpt that is not in its file": "<!-- test: excerpt=scenes/paper_pr.toml -->\n```toml\nl = 7\n```\n",
    "a prototype that is not the header's": "<!-- test: prototypes=paper_pr -->\n```c\nint NAME_range(const NAME_params *p, float *a, float *b);\n```\n",
    "a C file that does not compile": "<!-- test: compile=paper_pr -->\n```c\nint f(void) { return g; }\n```\n",
    "a scene with a mistake": '<!-- test: scene merge=scenes/paper_pr.toml -->\n```toml\n[uncertainty]\nm = "x[2, 1]"\n```\n',
    "an option the command does not have": "<!-- test: help=contactgen+plan -->\n```text\n--no-such-option\n```\n",
    "a text block after no command": "```text\nhello\n```\n",
    "a block with no test": "```yaml\na: 1\n```\n",
}


@pytest.mark.parametrize("what", sorted(BROKEN))
def test_the_harness_fails_a_broken_block(what, tmp_path):
    md = tmp_path / "broken.md"
    md.write_text("# a page\n\n" + BROKEN[what])
    with pytest.raises(AssertionError, match="broken.md:"):
        run_file(md, tmp_path / "run")


def test_the_harness_passes_a_matching_output(tmp_path):
    md = tmp_path / "fine.md"
    md.write_text("```sh\nprintf 'a 1\\nb\\nc\\nd 2\\n'\n```\n\n```text\na ...\n...\nd 2\n```\n")
    assert run_file(md, tmp_path / "run") == 2


def test_the_command_line_reference_is_current():
    """docs/cli.md's generated part is what the parsers say now (python -m contactgen.cli.cli_doc --write)."""
    from contactgen.cli import cli_doc
    from docblocks import ROOT

    text = (ROOT / "docs" / "cli.md").read_text()
    assert cli_doc.updated(text) == text, "docs/cli.md is stale: run python -m contactgen.cli.cli_doc --write"


def test_the_python_api_reference_is_current():
    """docs/api-reference.md is what the signatures and docstrings say now (python -m contactgen.cli.api_doc --write)."""
    from contactgen.cli import api_doc
    from docblocks import ROOT

    assert (ROOT / "docs" / "api-reference.md").read_text() == api_doc.render(), (
        "docs/api-reference.md is stale: run python -m contactgen.cli.api_doc --write"
    )


def test_every_public_c_function_is_in_a_tested_prototypes_block():
    """The C reference shows every function a user calls: the scene's (runtime/cc_scene_api.h), the
    integrator's, the tracker's, the robust bounds' and the numeric IK's solver (the cc_cone, cc_lp and cc_scene libraries are
    what the generated code calls, not the user)."""
    import re
    from docblocks import ROOT

    shown = set()
    for p in markdown_files():
        for b in parse(p):
            if "prototypes" in b.opts:
                shown |= set(re.findall(r"\b((?:NAME_|cc_)\w+)\s*\(", b.body))
    api = (ROOT / "runtime" / "cc_scene_api.h").read_text()
    want = {f"NAME_{f}" for f in re.findall(r"\bint P##_(\w+)\(", api)}
    for h in ("cc_phase.h", "cc_track.h", "cc_robust.h", "cc_ik.h"):
        text = (ROOT / "runtime" / h).read_text()
        want |= set(re.findall(r"^\s*(?:int|const char \*)\s*(cc_\w+)\s*\(", text, re.M))
    assert want and not want - shown, f"not in any prototypes block of the docs: {sorted(want - shown)}"
