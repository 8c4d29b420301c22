"""Every code block of README.md runs here, so that no example in it can break unnoticed.

The README's fenced blocks are read in order and each one must say what it is:

- ``bash`` (or ``sh``/``shell``): commands. Each command (a line, with its ``\\``
  continuations) runs with ``bash -euo pipefail`` in a scratch directory holding a copy of
  ``examples/`` (the files the README reads), with this repository's virtual environment first
  on ``PATH``, the way a user in a clone with the project installed runs it. Files a command
  writes (``fig4b.csv``, ``stack_b.json``) land in the scratch directory, never in the
  repository, and a later command of the same section reads them there.
- ``python``: a script, run by this environment's interpreter in the same scratch directory.
- ``text``: an output listing or a formula, never run.

Two kinds of command cannot simply be run inside the test suite, and are handled as follows:

- ``panel serve app`` serves until stopped. The Quick start's first command (which creates
  ``.venv``, installs ``.[app]`` and serves the dashboard) is run verbatim in a fresh copy of the
  repository, with only ``--address 127.0.0.1 --port <a free port>`` appended (the team's rules
  forbid fixed ports and servers beyond 127.0.0.1 in tests); the test waits until the page is
  served, fetches it and checks the server logged no error, then stops the server by its process
  group.
- ``bash scripts/run-tests.sh`` *is* the test suite: running it here would run this test again
  and double the run. CI runs exactly that command (``.ci/run``, checked below), so the full run
  is CI's own. Here every README form of it runs in the same fresh copy with ``--collect-only -q``
  appended: that proves the command sets up a machine that has only the first command's
  ``.venv`` (Debian packages, the ``[app,test]`` extras) and that pytest finds every test,
  including this one, without running them.

A bash block holding any other long-running command fails :func:`test_every_block_is_run_or_is_a_listing`,
so a new one cannot be skipped silently.
"""

from __future__ import annotations

import dataclasses
import os
import pathlib
import re
import shlex
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.error
import urllib.request

import pytest

from stm_vis_testkit.browser import README_PICTURES as REFERENCE_PICTURES

ROOT = pathlib.Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
VENV_BIN = pathlib.Path(sys.executable).parent

SHELL = {"bash", "sh", "shell"}
PYTHON = {"python", "py"}
LISTING = {"text"}
#: the test command: it is the suite itself, collected (not run) in a fresh copy
TEST_COMMAND = "bash scripts/run-tests.sh"
#: the server command: served, fetched and stopped in a fresh copy
SERVE_COMMAND = "panel serve app"
#: a first word that marks a command; used to find commands outside fenced bash blocks
COMMAND_WORDS = ("bash", "sh", "stm-vis", "python", "python3", "pip", "panel", "pytest", ".venv/", "CI=", "STM_VIS_")


@dataclasses.dataclass(frozen=True)
class Block:
    lang: str
    code: str
    line: int  # 1-based line of the opening fence
    section: str  # the "## " heading above it

    @property
    def id(self) -> str:
        return f"L{self.line}-{self.lang or 'unmarked'}"


def readme_blocks(text: str | None = None) -> list[Block]:
    """The fenced code blocks of the README, in order (``` fences; the info string's first word)."""
    text = README.read_text(encoding="utf-8") if text is None else text
    blocks, section, fence, lang, start, body = [], "", None, "", 0, []
    for number, line in enumerate(text.splitlines(), 1):
        if fence is None:
            if line.startswith("## "):
                section = line[3:].strip()
            m = re.match(r"^(```+)\s*(\S*)", line)
            if m:
                fence, lang, start, body = m.group(1), m.group(2).lower(), number, []
        elif line.strip() == fence:
            blocks.append(Block(lang, "\n".join(body) + "\n", start, section))
            fence = None
        else:
            body.append(line)
    assert fence is None, f"README.md: the fence opened on line {start} is never closed"
    return blocks


def commands(code: str) -> list[str]:
    """The commands of a shell block: lines joined across ``\\`` continuations, comments and
    blank lines dropped (a trailing ``# comment`` stays: bash ignores it)."""
    out, current = [], ""
    for raw in code.splitlines():
        line = raw.rstrip()
        if not current and (not line.strip() or line.lstrip().startswith("#")):
            continue
        if line.endswith("\\"):
            current += line[:-1] + " "
            continue
        out.append((current + line).strip())
        current = ""
    assert not current, f"a continuation runs off the end of the block: {current!r}"
    return out


def _strip_comment(command: str) -> str:
    """The command without its trailing ``# comment``, words re-quoted where they need it."""
    return shlex.join(shlex.split(command, comments=True))


def _is_test_command(command: str) -> bool:
    return _strip_comment(command).startswith(TEST_COMMAND)


def _serves(command: str) -> bool:
    return SERVE_COMMAND in _strip_comment(command)


BLOCKS = readme_blocks()
SHELL_BLOCKS = [b for b in BLOCKS if b.lang in SHELL]
PYTHON_BLOCKS = [b for b in BLOCKS if b.lang in PYTHON]


def _quick_start() -> Block:
    text = README.read_text(encoding="utf-8")
    start = text.index("\n## Quick start\n")
    line = text[:start].count("\n") + 2  # the heading's line
    first = [b for b in BLOCKS if b.line > line][0]
    return first


# -- the blocks themselves ------------------------------------------------------------------
def test_every_block_is_run_or_is_a_listing():
    assert len(BLOCKS) >= 8 and PYTHON_BLOCKS and SHELL_BLOCKS  # the parser found the README's blocks
    unmarked = [b.id for b in BLOCKS if b.lang not in SHELL | PYTHON | LISTING]
    assert unmarked == [], f"mark these blocks bash, python or text (an output listing): {unmarked}"
    quick = _quick_start()
    for block in SHELL_BLOCKS:
        for command in commands(block.code):
            if _serves(command):  # only the Quick start serves, and that is run in a fresh copy below
                assert block == quick, f"{block.id}: a server command outside the Quick start: {command!r}"


def test_no_command_hides_outside_a_fenced_block():
    # an indented (4-space) Markdown code block is not run here: a command there must be fenced
    text = README.read_text(encoding="utf-8")
    fenced = set()
    for b in BLOCKS:
        fenced.update(range(b.line, b.line + b.code.count("\n") + 2))
    hidden = []
    previous = ""
    for number, line in enumerate(text.splitlines(), 1):
        starts_block = line.startswith("    ") and not previous.strip()  # after a blank line, not a list item
        if number not in fenced and starts_block and line.strip().startswith(COMMAND_WORDS):
            hidden.append(f"README.md:{number}: {line.strip()}")
        previous = line if number not in fenced else "x"
    assert hidden == [], "fence these commands as ```bash so that they run:\n" + "\n".join(hidden)


def test_quick_start_opens_with_two_commands_for_a_fresh_machine():
    text = README.read_text(encoding="utf-8")
    section = text[text.index("\n## Quick start\n") + len("\n## Quick start\n") :]
    first_content = next(line for line in section.splitlines() if line.strip())
    assert first_content.startswith("```bash"), "the Quick start must open with its code block"
    quick = _quick_start()
    serve, test = commands(quick.code)  # exactly two commands
    # one sets up and starts the dashboard; the other sets up and runs every test
    assert "python3 -m venv .venv" in serve and "pip install" in serve and _serves(serve)
    assert _strip_comment(test) == TEST_COMMAND  # no arguments: every test
    ci = [c for c in commands((ROOT / ".ci" / "run").read_text()) if not c.startswith(("set ", "cd ", "export "))]
    assert ci == [TEST_COMMAND], "CI must run exactly the README's test command"


# -- running them ---------------------------------------------------------------------------
@pytest.fixture(scope="module")
def scratch(tmp_path_factory):
    """A directory with a copy of examples/, shared by the README's blocks in their order."""
    d = tmp_path_factory.mktemp("readme")
    shutil.copytree(ROOT / "examples", d / "examples")
    return d


def _env(path_first: pathlib.Path | None) -> dict:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTEST", "VIRTUAL_ENV", "PYTHONPATH"))}
    parts = [p for p in env.get("PATH", "").split(os.pathsep) if p and pathlib.Path(p) != VENV_BIN]
    env["PATH"] = os.pathsep.join(([str(path_first)] if path_first else []) + parts)
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    return env


@pytest.mark.parametrize("block", [b for b in SHELL_BLOCKS if b != _quick_start()], ids=lambda b: b.id)
def test_shell_block_runs(block, scratch):
    ran = 0
    for command in commands(block.code):
        if _is_test_command(command):  # collected in the fresh copy (test_quick_start_on_a_fresh_copy)
            continue
        out = subprocess.run(
            ["bash", "-euo", "pipefail", "-c", command],
            cwd=scratch,
            env=_env(VENV_BIN),
            capture_output=True,
            text=True,
            timeout=600,
        )
        assert out.returncode == 0, f"README.md:{block.line}: {command}\n{out.stdout[-2000:]}\n{out.stderr[-4000:]}"
        assert "error" not in out.stderr.lower(), f"README.md:{block.line}: {command}\n{out.stderr[-4000:]}"
        assert out.stdout.strip() or "-o " in command or "--save-stack" in command, f"{command}: no output"
        ran += 1
    only_tests = all(_is_test_command(c) for c in commands(block.code))
    assert ran or only_tests


@pytest.mark.parametrize("block", PYTHON_BLOCKS, ids=lambda b: b.id)
def test_python_block_runs(block, scratch):
    out = subprocess.run(
        [sys.executable, "-"],
        input=block.code,
        cwd=scratch,
        env=_env(VENV_BIN),
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert out.returncode == 0, f"README.md:{block.line}:\n{out.stdout[-2000:]}\n{out.stderr[-4000:]}"
    # a README example that prints a warning would puzzle its reader as much as an error
    assert out.stderr == "", f"README.md:{block.line} printed to stderr:\n{out.stderr[-4000:]}"


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _fresh_copy(dest: pathlib.Path) -> None:
    """The repository's files as a clone would have them (tracked and new, not ignored), without
    .venv or build output: what a fresh machine starts from."""
    listed = (
        subprocess.run(
            ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
            cwd=ROOT,
            capture_output=True,
            check=True,
        )
        .stdout.decode()
        .split("\0")
    )
    for name in filter(None, listed):
        src = ROOT / name
        if src.is_file():  # a deleted, not yet committed file is listed but gone
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / name)


def _stop(proc: subprocess.Popen) -> None:
    """Stop the server started here: its own process group (bash, panel), nothing else."""
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=20)


@pytest.mark.slow
def test_quick_start_on_a_fresh_copy(tmp_path):
    """The Quick start's two commands, in order, on a copy of the repository with no .venv."""
    repo = tmp_path / "stm-vis"
    _fresh_copy(repo)
    assert not (repo / ".venv").exists()
    serve, test = commands(_quick_start().code)
    env = _env(None)  # only the machine's own python3 and tools, not this environment's

    # 1. set up and serve the dashboard; fetch the page; stop the server
    port = _free_port()
    log = tmp_path / "serve.log"
    with open(log, "w") as fh:
        proc = subprocess.Popen(
            ["bash", "-euo", "pipefail", "-c", f"{serve} --address 127.0.0.1 --port {port}"],
            cwd=repo,
            env=env,
            stdout=fh,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
    try:
        deadline = time.monotonic() + 1500  # a venv and the [app] extras from the registry first
        page = None
        while time.monotonic() < deadline and proc.poll() is None:
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}/app", timeout=120) as r:
                    page = (r.status, r.read().decode("utf-8", "replace"))
                break
            except (urllib.error.URLError, ConnectionError, TimeoutError):
                time.sleep(2)
        text = log.read_text()
        assert page is not None, f"the dashboard never answered (exit {proc.poll()}):\n{text[-4000:]}"
        status, body = page
        assert status == 200 and "bokeh" in body.lower(), body[:2000]
        time.sleep(2)  # the session's document is built on that request; let its log lines arrive
        text = log.read_text()
        assert "Traceback" not in text and "ERROR" not in text, text[-4000:]
    finally:
        _stop(proc)
    assert (repo / ".venv" / "bin" / "panel").exists()

    # 2. every README form of the test command: it sets up the rest and collects every test
    forms = [c for b in SHELL_BLOCKS for c in commands(b.code) if _is_test_command(c)]
    assert forms[0] == test and len(forms) >= 2  # the Quick start's, and the quick inner loop
    collected = {}
    for command in forms:
        out = subprocess.run(
            ["bash", "-euo", "pipefail", "-c", f"{_strip_comment(command)} --collect-only -q"],
            cwd=repo,
            env=env,
            capture_output=True,
            text=True,
            timeout=1800,
        )
        assert out.returncode == 0, f"{command}\n{out.stdout[-3000:]}\n{out.stderr[-3000:]}"
        m = re.search(r"(\d+)(?:/\d+)? tests? (?:collected|selected)", out.stdout)
        assert m, out.stdout[-3000:]
        ids = {line.strip() for line in out.stdout.splitlines() if "::" in line}
        assert len(ids) == int(m.group(1)), out.stdout[-3000:]
        collected[command] = ids
    everything = collected[test]
    this = "tests/test_readme.py::test_quick_start_on_a_fresh_copy"  # marked slow
    assert this in everything
    for folder in ("tests/vis_core/", "tests/app/", "tests/browser/test_browser_controls.py", "tests/deploy/"):
        assert any(i.startswith(folder) for i in everything), folder  # every test, the browser's too
    for command, ids in collected.items():
        if command != test:  # the quick inner loop: a part of the suite, without the slow tests
            assert ids < everything and this not in ids, command
            assert not any(i.startswith("tests/browser/test_browser_controls.py") for i in ids), command  # browser


#: README picture -> the browser test's reference it shows (the same bytes: the reference is the
#: picture a test made and a person looked at, so a README picture can only be as old as it;
#: updating a reference writes its picture too: stm_vis_testkit.browser.match_reference)
README_PICTURES = {doc: f"tests/browser/reference/{ref}" for ref, doc in REFERENCE_PICTURES.items()}


def test_every_readme_picture_is_its_current_reference():
    text = README.read_text(encoding="utf-8")
    shown = set(re.findall(r"(docs/[\w./-]+\.png)", text))
    assert shown == set(README_PICTURES), f"README shows {sorted(shown)}; map each to its reference above"
    stale = [doc for doc, ref in README_PICTURES.items() if (ROOT / doc).read_bytes() != (ROOT / ref).read_bytes()]
    assert not stale, (f"{stale} differ from the reference they show: after updating a reference and looking at "
                       "it, copy it over the README picture (cp <reference> <picture>)")
