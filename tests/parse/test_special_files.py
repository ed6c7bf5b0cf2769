"""Inputs that are not .vrscene files: special files are refused before reading, and errors in a
file that is not a scene quote none of its text.

A FIFO, a device or a folder, as the scene or as an ``#include``, is an error naming what it is
(never a read: ``/dev/zero`` would fill memory, a FIFO would block forever). A file that does not
look like a .vrscene (``/etc/passwd`` behind a ``x.vrscene`` link, a key file, binary data) gets
one error with no token of it, and the recovering reader keeps it whole as one unreadable span;
in a scene, messages quote at most a short token.
"""

from __future__ import annotations

import os
import threading
from pathlib import Path
from typing import Any, Callable

import pytest
from hypothesis import given
from hypothesis import strategies as st

import vrtools
from vrtools import VrsceneError
from vrtools.parse.errors import QUOTE_LIMIT
from vrtools.parse.parser import looks_like_scene

from .test_properties import _settings

needs_fifo = pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs on this system")
needs_dev_zero = pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="no /dev/zero")


def finishes(fn: Callable[[], Any], fifo: Path | None = None) -> Any:
    """``fn()`` in a thread; a call still blocked after 20 s is a failure (the FIFO is then opened
    for writing, so that the thread ends and the test run goes on)."""
    out: dict[str, Any] = {}

    def run() -> None:
        try:
            out["value"] = fn()
        except BaseException as exc:   # noqa: BLE001  (handed to the test below)
            out["error"] = exc

    t = threading.Thread(target=run, daemon=True)
    t.start()
    t.join(20)
    if t.is_alive():
        if fifo is not None:
            with open(fifo, "w"):
                pass
        t.join(5)
        raise AssertionError("reading blocked on a special file")
    if "error" in out:
        raise out["error"]
    return out.get("value")


@needs_fifo
@pytest.mark.parametrize("recover", [False, True])
def test_a_fifo_scene_is_refused_without_blocking(tmp_path: Path, recover: bool) -> None:
    fifo = tmp_path / "pipe.vrscene"
    os.mkfifo(fifo)
    with pytest.raises(VrsceneError) as info:
        finishes(lambda: vrtools.load(fifo, recover=recover), fifo)
    assert str(info.value) == f"{fifo}: is a FIFO, not a regular file"


@needs_dev_zero
def test_a_device_scene_is_refused_before_reading() -> None:
    with pytest.raises(VrsceneError) as info:
        finishes(lambda: vrtools.load("/dev/zero"))
    assert str(info.value) == "/dev/zero: is a device, not a regular file"


def test_a_folder_scene_is_refused(tmp_path: Path) -> None:
    with pytest.raises(VrsceneError, match="is a folder, expected a .vrscene file"):
        vrtools.load(tmp_path)


@needs_fifo
def test_a_fifo_include_is_refused_without_blocking(tmp_path: Path) -> None:
    fifo = tmp_path / "pipe.vrscene"
    os.mkfifo(fifo)
    root = tmp_path / "root.vrscene"
    root.write_text('#include "pipe.vrscene"\nNode n {\n  visible=1;\n}\n')
    with pytest.raises(VrsceneError) as info:
        finishes(lambda: vrtools.load(root), fifo)
    assert info.value.kind == "include" and (info.value.line, info.value.col) == (1, 11)
    assert "included file 'pipe.vrscene' is a FIFO, not a regular file" in info.value.message
    scene = finishes(lambda: vrtools.load(root, recover=True), fifo)
    assert [p.name for p in scene] == ["n"]
    (inc,) = scene.includes
    assert (inc.loaded, inc.reason) == (False, "not a regular file")
    assert [e.kind for e in scene.errors] == ["include"]


@needs_dev_zero
def test_a_device_include_is_refused_before_reading(tmp_path: Path) -> None:
    root = tmp_path / "root.vrscene"
    root.write_text('#include "/dev/zero"\n')
    with pytest.raises(VrsceneError, match="included file '/dev/zero' is a device, not a regular file"):
        finishes(lambda: vrtools.load(root, include_root="/"))
    with pytest.raises(VrsceneError, match="outside the allowed root"):   # and by default not even looked at
        vrtools.load(root)


def test_a_folder_include_is_refused(tmp_path: Path) -> None:
    (tmp_path / "sub.vrscene").mkdir()
    root = tmp_path / "root.vrscene"
    root.write_text('#include "sub.vrscene"\n')
    with pytest.raises(VrsceneError, match="included file 'sub.vrscene' is a folder, not a file"):
        vrtools.load(root)


# ---- files that are not scenes: no message quotes them ------------------------------------------

PASSWD = ("root:x:0:0:root:/root:/bin/bash\n"
          "daemon:x:1:1:daemon:/usr/sbin:/usr/sbin/nologin\n"
          "zelda:x:1000:1000:Zelda Secret,,,:/home/zelda:/bin/zsh\n")
NOT_SCENES = {
    "passwd": PASSWD,
    "key": "-----BEGIN OPENSSH PRIVATE KEY-----\nb3BlbnNzaC1rZXktdjEAAAAABG5vbmUAAAAEbm9uZQ\n-----END OPENSSH PRIVATE KEY-----\n",
    "env": "API_TOKEN=ghp_s3cr3tT0k3nValue\nDB_PASSWORD = hunter2;\n",
    "ini": "[server]\nhost = db.internal\npassword = hunter2\n",
    "json": '{"token": "s3cr3t", "nested": {"k": 1}}\n',
    "binary": "\x7fELF\x02\x01\x01\x00\x00secretsymbol\x00",
}
SECRETS = ["root", "daemon", "zelda", "Zelda", "bash", "nologin", "OPENSSH", "b3Bl", "API_TOKEN", "ghp_",
           "hunter2", "DB_PASSWORD", "server", "password", "token", "s3cr3t", "ELF", "secretsymbol"]


@pytest.mark.parametrize("name", sorted(NOT_SCENES))
def test_errors_in_a_file_that_is_not_a_scene_quote_none_of_it(tmp_path: Path, name: str) -> None:
    text = NOT_SCENES[name]
    path = tmp_path / "x.vrscene"
    path.write_text(text, encoding="utf-8", newline="")
    assert not looks_like_scene(text)
    with pytest.raises(VrsceneError) as info:
        vrtools.load(path)
    scene = vrtools.load(path, recover=True)
    messages = [str(info.value)] + [str(e) for e in scene.errors]
    assert len(scene.errors) == 1 and str(scene.errors[0]) == str(info.value)   # one error, then it stops
    for message in messages:
        assert not [s for s in SECRETS if s in message.replace(str(path), "")], message
    assert "expected a plugin block 'Type name {' or #include" in info.value.message
    assert vrtools.dumps(scene) == text and scene.plugins == []                  # kept whole, as one span


def test_the_passwd_message_in_full(tmp_path: Path) -> None:
    path = tmp_path / "x.vrscene"
    path.write_text(PASSWD)
    with pytest.raises(VrsceneError) as info:
        vrtools.load(path)
    assert str(info.value) == (f"{path}:1:1: expected a plugin block 'Type name {{' or #include, found other "
                               "text: this does not look like a .vrscene file")


WORD = st.text("QWXZJKVY0123456789", min_size=6, max_size=14)


@_settings(200)
@given(st.lists(st.tuples(WORD, st.sampled_from([":", "=", " ", ";", ",", "=\"", "(", "", "/"])), min_size=1,
                max_size=12), st.sampled_from(["\n", "\r\n", " "]))
def test_no_word_of_a_random_non_scene_reaches_a_message(words: list[tuple[str, str]], nl: str) -> None:
    text = nl.join(w + sep + w for w, sep in words)
    try:
        vrtools.loads(text)
    except VrsceneError as err:
        messages = [err.message]
    else:
        messages = []
    messages += [e.message for e in vrtools.loads(text, recover=True).errors]
    if not looks_like_scene(text):
        assert len(messages) == 2
    for m in messages:
        assert not [w for w, _ in words if w in m], m


def test_in_a_scene_messages_quote_short_tokens_only() -> None:
    long_name = "n" * 300
    text = f"Node a {{\n  x=1 {long_name};\n}}\nNode {long_name} {{\n  y=2;\n"
    errors = vrtools.loads(text, recover=True).errors
    assert len(errors) == 2
    for e in errors:
        assert long_name[:QUOTE_LIMIT] not in e.message and "(300 characters)" in e.message, e.message
    with pytest.raises(VrsceneError, match=r"found 'n{56}\.\.\. \(300 characters\)'"):
        vrtools.loads(text)


def test_a_damaged_scene_is_still_read_and_reported_in_full() -> None:
    text = "<<<<<<< HEAD\nNode a {\n  visible=1;\n}\n=======\nNode a {\n  visible=0;\n}\n>>>>>>> other\n"
    assert looks_like_scene(text)
    scene = vrtools.loads(text, recover=True)
    assert [e.line for e in scene.errors] == [1, 5, 9] and scene["a"]["visible"] == 0
    assert "found '<<<<<<<'" in scene.errors[0].message
