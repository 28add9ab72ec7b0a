"""
Replay's outputs in its --out directory: replaced only on success, never over others' files.

replay writes three outputs into DIR: `metrics.json` (file), `replay.png` (file) and
`replay_bag/` (directory), and keeps a marker, `DIR/.replay-outputs.json`, naming the ones it
wrote there. The rules:

- an output is *replay's own* when the marker lists its name and it is still of its kind
  (a regular file, or a directory; a symlink never is);
- before anything is written (`check`), each output about to be written must not exist or be
  replay's own; otherwise the replay is refused (OutputError) and nothing is touched;
- `publish` writes every output into a fresh hidden directory inside DIR, then removes
  replay's own earlier outputs (metrics.json first) and moves the new ones in (metrics.json
  last), so a metrics.json in DIR always belongs to the outputs next to it;
- after a failed replay, `discard` removes replay's own earlier outputs, so DIR holds no
  outputs of an older run that could pass for this one's. Nothing else in DIR is removed,
  whatever the marker says: only the three names above are ever deleted.
"""
import json
import os
from pathlib import Path
import shutil
import tempfile

METRICS = 'metrics.json'
PLOT = 'replay.png'
OUTPUT_BAG = 'replay_bag'
KINDS = {METRICS: 'file', PLOT: 'file', OUTPUT_BAG: 'dir'}
MARKER = '.replay-outputs.json'
WRITER = 'friwalk_socnav replay'


class OutputError(ValueError):
    """--out cannot take the outputs without overwriting what replay did not write."""


def _kind(path):
    """Return 'file', 'dir', 'other' (symlink, device...) or None when path does not exist."""
    if path.is_symlink():
        return 'other'
    if path.is_dir():
        return 'dir'
    if path.is_file():
        return 'file'
    return 'other' if os.path.lexists(path) else None


def _marker(out_dir, strict=True):
    """
    Return the output names the marker of out_dir lists (a set; empty without a marker).

    strict: a marker that is not replay's raises OutputError; else it lists nothing.
    """
    path = out_dir / MARKER
    if _kind(path) is None:
        return set()
    try:
        doc = json.loads(path.read_text(encoding='utf-8'))
        if not (isinstance(doc, dict) and doc.get('written_by') == WRITER
                and isinstance(doc.get('outputs'), list)):
            raise ValueError('not a replay marker')
        return {name for name in doc['outputs'] if name in KINDS}
    except (OSError, UnicodeDecodeError, ValueError):
        if strict:
            raise OutputError(f'--out {out_dir}: {MARKER} is not the marker replay writes '
                              '(remove it or choose another --out)') from None
        return set()


def _own(out_dir, names):
    """Return the names among `names` that are replay's own outputs in out_dir now."""
    return {n for n in names if n in KINDS and _kind(out_dir / n) == KINDS[n]}


def check(out_dir, names):
    """
    Raise OutputError unless out_dir can take the outputs `names` (see the module rules).

    Touches nothing. out_dir may not exist yet (it is created by publish).
    """
    out_dir = Path(out_dir)
    kind = _kind(out_dir)
    if kind is None:
        return
    if kind != 'dir':
        raise OutputError(f'--out {out_dir} exists and is not a directory')
    listed = _marker(out_dir)
    for name in names:
        found = _kind(out_dir / name)
        if found is not None and not (name in listed and found == KINDS[name]):
            what = {'dir': 'a directory', 'file': 'a file'}.get(found, 'something')
            raise OutputError(f'--out {out_dir}: {name} exists ({what}) and replay did not '
                              f'write it (not in {MARKER}); not replacing it: move it away or '
                              'choose another --out')


def publish(out_dir, writers):
    """
    Write the outputs and move them into out_dir; return their paths.

    writers: [(name, write(path))] with names from KINDS; write creates the output at the
    given path. Raises OutputError (see check) before writing; a writer's exception leaves
    out_dir as it was (the temporary directory is removed) and propagates.
    """
    out_dir = Path(out_dir)
    names = [name for name, _write in writers]
    check(out_dir, names)
    out_dir.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix='.replay-', dir=out_dir))
    try:
        for name, write in writers:
            write(tmp / name)
            if _kind(tmp / name) != KINDS[name]:
                raise RuntimeError(f'replay output {name} was not written as a {KINDS[name]}')
        old = _own(out_dir, _marker(out_dir))
        _write_marker(out_dir, tmp, old | set(names))   # a crash from here on leaves it true
        _remove(out_dir, old)
        for name in sorted(names, key=lambda n: n == METRICS):   # metrics.json last
            os.replace(tmp / name, out_dir / name)
        _write_marker(out_dir, tmp, set(names))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return [out_dir / name for name in names]


def discard(out_dir):
    """
    Remove replay's own outputs from out_dir (after a failed replay); never raises.

    Leaves everything the marker does not list, and the directory itself.
    """
    out_dir = Path(out_dir)
    try:
        if _kind(out_dir) != 'dir':
            return
        listed = _marker(out_dir)
        _remove(out_dir, _own(out_dir, listed))
        if _kind(out_dir / MARKER) == 'file':
            (out_dir / MARKER).unlink()
    except (OSError, OutputError):   # a marker that is not replay's: nothing is removed
        pass


def _remove(out_dir, names):
    """Delete the outputs `names` of out_dir, metrics.json first (they are replay's own)."""
    for name in sorted(names, key=lambda n: n != METRICS):
        path = out_dir / name
        if KINDS[name] == 'dir':
            shutil.rmtree(path)
        else:
            path.unlink()


def _write_marker(out_dir, tmp, names):
    """Atomically write the marker of out_dir listing `names` (via a file in tmp)."""
    text = json.dumps({'written_by': WRITER, 'outputs': sorted(names)}, indent=2) + '\n'
    (tmp / MARKER).write_text(text, encoding='utf-8')
    os.replace(tmp / MARKER, out_dir / MARKER)
