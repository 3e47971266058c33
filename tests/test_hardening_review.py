"""The reliability and security review's cases (issue 24), rerun: no internal error, no hang, no
silently wrong table, no multi-line error, and a study cluster no one else can join.

Cheap cases run in process through ``robowing.cli.main``; those that need Dask share one
local cluster (TLS, temporary credentials) for the module. Every socket is on 127.0.0.1.
"""

from __future__ import annotations

import json
import os
import re
import signal
import socket
import threading
from functools import partial
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from conftest import protocol_toml
from robowing.cli import main, one_line
from robowing.experiments.output_lock import lock_path, output_lock
from robowing.experiments.output_files import parts_dir
from robowing.kinematics.config import InputError

distributed = pytest.importorskip("distributed")

from robowing.experiments.study import engine as engine_module  # noqa: E402
from robowing.experiments.study.runner import local_cluster, run_study  # noqa: E402
from robowing.experiments.study.spec import load_study  # noqa: E402


def cli(argv, capsys) -> tuple[int, list[str], str]:
    capsys.readouterr()
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.err.strip().splitlines(), out.out


def one_line_error(code, err, *fragments, status=2):
    assert code == status, err
    assert len(err) == 1, err
    assert "internal error" not in err[0] and "Traceback" not in err[0], err[0]
    for f in fragments:
        assert f in err[0], err[0]


SPEC = """
[study]
name = "{name}"
seed = {seed}
[measure]
axes = ["roll"]
[base]
n_symmetric = 1
n_measured = 1
n_trailing = 0
sample_rate_hz = 125.0
noise = false
trials = 1
[vary]
{vary}
"""


def write_spec(path: Path, vary: str = "freq_hz = [0.4, 0.45]", name: str = "tiny", seed: int = 1) -> Path:
    varied = {line.split("=")[0].strip() for line in vary.splitlines() if "=" in line}
    text = "\n".join(line for line in SPEC.format(name=name, seed=seed, vary=vary).splitlines() if line.split(" = ")[0] not in varied or line in vary)
    path.write_text(text + "\n")
    return path


def same_table(a, b) -> bool:
    """Same columns and values (NaN equal to NaN: a single noise trial's std is NaN)."""
    if a.column_names != b.column_names or a.num_rows != b.num_rows:
        return False
    for name in a.column_names:
        x, y = a.column(name).to_pylist(), b.column(name).to_pylist()
        if any(not (u == v or (isinstance(u, float) and isinstance(v, float) and u != u and v != v)) for u, v in zip(x, y)):
            return False
    return True


@pytest.fixture(scope="module")
def cluster():
    c = local_cluster(1)
    yield c
    c.close()


@pytest.fixture(scope="module")
def client(cluster):
    cl = distributed.Client(cluster)
    yield cl
    cl.close()


# -- security --------------------------------------------------------------------------------
def test_the_local_cluster_speaks_tls_and_refuses_a_client_without_its_credentials(cluster, client):
    assert cluster.scheduler_address.startswith("tls://127.0.0.1:")
    assert client.submit(int, "2").result() == 2  # the study's own client has them
    from distributed.security import Security

    for address, security in [
        (cluster.scheduler_address, None),  # no credentials at all
        (cluster.scheduler_address, Security.temporary()),  # a certificate the cluster never issued
        (cluster.scheduler_address.replace("tls://", "tcp://"), None),  # cleartext to the TLS port
    ]:
        with pytest.raises(InputError, match="cannot connect"):
            engine_module._probe(address, security, timeout_s=10)
    # The study's own credentials pass the same probe.
    engine_module._probe(cluster.scheduler_address, cluster.security, timeout_s=10)


def test_a_tls_scheduler_with_a_security_file_runs_a_study(cluster, tmp_path, capsys):
    sec = cluster.security  # PEM text; written to files as a user's would be
    for name, pem in (("ca.pem", sec.tls_ca_file), ("cert.pem", sec.tls_client_cert), ("key.pem", sec.tls_client_key)):
        (tmp_path / name).write_text(pem)
    (tmp_path / "sec.toml").write_text('[tls]\nca_file = "ca.pem"\ncert = "cert.pem"\nkey = "key.pem"\n')
    spec = write_spec(tmp_path / "s.toml", "freq_hz = [0.4]")
    out = tmp_path / "remote.parquet"
    code, err, stdout = cli(["study", spec, "--out", out, "--scheduler", cluster.scheduler_address, "--security", tmp_path / "sec.toml", "--quiet"], capsys)
    assert code == 0, err
    assert pq.read_table(out).column("scheduler").to_pylist() == [cluster.scheduler_address]


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["--scheduler", "tls://127.0.0.1:1"], "needs credentials"),
        (["--scheduler", "ucx://127.0.0.1:8786"], "ucx:// transport is not supported"),
        (["--scheduler", "inproc://x"], "not supported"),
        (["--scheduler", "tcp://192.0.2.7:8786"], "cleartext tcp:// to another machine"),
        (["--scheduler", "tcp://example.org:8786"], "--insecure"),
        (["--scheduler", "tcp://127.0.0.1:8786", "--security", "sec.toml"], "needs a tls:// address"),
        (["--scheduler", "tls://127.0.0.1:8786", "--security", "missing.toml"], "file not found"),
        (["--scheduler", "tls://127.0.0.1:8786", "--security", "badsec.toml"], "missing key 'cert'"),
        (["--scheduler", "tls://127.0.0.1:8786", "--security", "nopem.toml"], "file not found"),
        (["--insecure"], "for a running cluster only"),
        (["--scheduler", "tcp://127.0.0.1:notaport"], "scheduler = "),
    ],
)
def test_engine_arguments_are_checked_in_one_line(argv, fragment, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "sec.toml").write_text('[tls]\nca_file = "ca.pem"\ncert = "c.pem"\n')
    (tmp_path / "badsec.toml").write_text('[tls]\nca_file = "ca.pem"\n')
    (tmp_path / "nopem.toml").write_text('[tls]\nca_file = "nowhere.pem"\ncert = "c.pem"\n')
    code, err, _ = cli(["study", "smoke", "--out", "x.parquet", *argv], capsys)
    one_line_error(code, err, fragment)
    assert not parts_dir(tmp_path / "x.parquet").exists()


# -- hangs and peers that are not Dask: every connection bounded ------------------------------
class Peer:
    """A TCP server on 127.0.0.1 that accepts and then stays silent, sends garbage or answers
    as an HTTP server would."""

    def __init__(self, kind: str):
        self.kind = kind
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen()
        self.port = self.sock.getsockname()[1]
        self.conns: list[socket.socket] = []
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self):
        while True:
            try:
                c, _ = self.sock.accept()
            except OSError:
                return
            self.conns.append(c)
            if self.kind == "garbage":
                c.sendall(b"\xff" * 64)
            elif self.kind == "http":
                c.sendall(b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\n\r\n")

    def close(self):
        for c in self.conns:
            c.close()
        self.sock.close()


@pytest.mark.parametrize("kind, fragment", [("silent", "no answer within 1 s"), ("garbage", "not a Dask scheduler"), ("http", "not a Dask scheduler")])
def test_a_peer_that_is_not_a_dask_scheduler_is_one_line_not_a_hang(kind, fragment, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(engine_module, "CONNECT_TIMEOUT_S", 1.0)
    peer = Peer(kind)
    try:
        spec = write_spec(tmp_path / "s.toml", "freq_hz = [0.4]")
        out = tmp_path / "h.parquet"
        code, err, _ = cli(["study", spec, "--out", out, "--scheduler", f"tcp://127.0.0.1:{peer.port}"], capsys)
        one_line_error(code, err, fragment)
        # A failed connect leaves no parts folder (its manifest refused the retry before).
        assert not parts_dir(out).exists()
        code, err, _ = cli(["study", spec, "--out", out, "--scheduler", f"tcp://127.0.0.1:{peer.port}"], capsys)
        one_line_error(code, err, fragment)
    finally:
        peer.close()


@pytest.mark.parametrize(
    "content, fragment",
    [("", "not JSON"), ("garbage{", "not JSON"), ('{"type": "Scheduler"}', 'no "address"'), ('["tcp://127.0.0.1:1"]', "a JSON list"), ('{"address": 5}', 'no "address"')],
    ids=["empty", "garbage", "no-address", "list", "number"],
)
def test_a_bad_scheduler_file_is_one_line(content, fragment, tmp_path, capsys):
    f = tmp_path / "sched.json"
    f.write_text(content)
    code, err, _ = cli(["study", "smoke", "--out", tmp_path / "x.parquet", "--scheduler-file", f], capsys)
    one_line_error(code, err, fragment)


def test_a_scheduler_file_naming_another_host_in_cleartext_is_refused(tmp_path, capsys):
    f = tmp_path / "sched.json"
    f.write_text(json.dumps({"address": "tcp://192.0.2.7:8786"}))
    code, err, _ = cli(["study", "smoke", "--out", tmp_path / "x.parquet", "--scheduler-file", f], capsys)
    one_line_error(code, err, "cleartext")


# -- locks and parts folders: never through a link -------------------------------------------
def test_a_symlinked_lock_is_refused_and_its_target_untouched(tmp_path, capsys):
    victim = tmp_path / "VICTIM"
    victim.write_text("precious\n")
    out = tmp_path / "x.mcap"
    lock_path(out).symlink_to(victim)
    code, err, _ = cli(["sweep", "--protocol", "ci_reduced", "--out", out, "--quiet"], capsys)
    one_line_error(code, err, "symbolic link")
    assert victim.read_text() == "precious\n"


def test_a_hard_linked_lock_is_refused_and_its_target_untouched(tmp_path):
    victim = tmp_path / "VICTIM"
    victim.write_text("precious\n")
    out = tmp_path / "x.mcap"
    os.link(victim, lock_path(out))
    with pytest.raises(InputError, match="hard links"):
        with output_lock(out):
            pass
    assert victim.read_text() == "precious\n"


def _tiny_protocol(tmp_path: Path) -> Path:
    p = tmp_path / "p.toml"
    p.write_text(protocol_toml("tiny", 0, '[[sweep]]\nname = "spin"\naxes = ["roll"]\nfreq_hz = [0.35]\nomega_deg_s = [4.0, 8.0]\n', n_symmetric=1))
    return p


def _plant_parts(what: str, parts, part: str, tmp_path):
    """A parts folder that is a link to someone else's folder (``folder-link``), or holds a link
    to someone else's file (``part-link``) or a directory (``part-dir``) under the part name
    ``part``; returns the someone-else folder, whose file must survive."""
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (elsewhere / part).write_text("someone else's")
    if what == "folder-link":
        parts.symlink_to(elsewhere)
    else:
        parts.mkdir()
        if what == "part-link":
            (parts / part).symlink_to(elsewhere / part)
        else:
            (parts / part).mkdir()
    return elsewhere


@pytest.mark.parametrize("what", ["folder-link", "part-link", "part-dir"])
def test_a_sweep_refuses_links_and_directories_in_its_parts_folder(what, tmp_path, capsys):
    out = tmp_path / "x.mcap"
    parts = parts_dir(out)
    elsewhere = _plant_parts(what, parts, "00000.mcap", tmp_path)
    if what != "folder-link":
        (parts / "manifest.json").write_text("{}")
    argv = ["sweep", "--protocol", _tiny_protocol(tmp_path), "--out", out, "--quiet", "--workers", "1"]
    if what != "folder-link":
        argv.append("--force")
    code, err, _ = cli(argv, capsys)
    if what == "part-link":  # --force: our name, so the link (never its target) goes and the sweep runs
        assert code == 0, err
    else:
        one_line_error(code, err, "symbolic link" if what == "folder-link" else "a directory in the name of a part")
    assert (elsewhere / "00000.mcap").read_text() == "someone else's"


@pytest.mark.parametrize("what", ["folder-link", "part-link", "part-dir"])
def test_a_study_refuses_links_and_directories_in_its_parts_folder(what, tmp_path, client):
    spec = load_study(write_spec(tmp_path / "s.toml"))
    out = tmp_path / "x.parquet"
    elsewhere = _plant_parts(what, parts_dir(out), "0000000000-0000000001.parquet", tmp_path)
    with pytest.raises(InputError, match="symbolic link" if "link" in what else "a directory in the name of a part"):
        run_study(spec, out, client=client, resume=True, progress=False)
    assert (elsewhere / "0000000000-0000000001.parquet").read_text() == "someone else's"


# -- verified resume: the Parquet fuzz -------------------------------------------------------
@pytest.fixture(scope="module")
def fuzz_parts(tmp_path_factory, client):
    """A 6-cell study interrupted after every cell is a part (so resume has parts to judge),
    and the table a clean run gives."""
    d = tmp_path_factory.mktemp("fuzz")
    spec = load_study(write_spec(d / "s.toml", "freq_hz = [0.4, 0.42, 0.44, 0.46, 0.48, 0.5]"))
    clean = d / "clean.parquet"
    run_study(spec, clean, client=client, scheduler_label="local", progress=False, task_seconds=1e-6)
    kept = d / "kept.parquet"

    class Stop(Exception):
        pass

    def stop_at_last(start, stop):
        if stop == spec.n_cells:
            raise Stop

    with pytest.raises(Stop):
        run_study(spec, kept, client=client, scheduler_label="local", progress=False, task_seconds=1e-6, on_part=stop_at_last)
    return spec, pq.read_table(clean), parts_dir(kept)


def _damages(parts: Path, rng: np.random.Generator):
    """(label, function of a fresh copy of the parts folder) — ≥ 40 byte flips across the parts
    and their manifests, ≥ 10 swaps, copies and truncations."""
    names = sorted(p.name for p in parts.glob("*.parquet"))
    out = []
    for i in range(44):
        name = names[i % len(names)]
        size = (parts / name).stat().st_size
        at = int(rng.integers(size)) if i % 4 else 20  # offset 20 too: the review's cell_key 1 -> 84
        bit = int(rng.integers(8))

        def flip(d, name=name, at=at, bit=bit):
            b = bytearray((d / name).read_bytes())
            b[at] ^= 1 << bit
            (d / name).write_bytes(bytes(b))

        out.append((f"flip {name}@{at}", flip))
    for i in range(4):
        rec = names[i].replace(".parquet", ".json")

        def flip_record(d, rec=rec):
            b = bytearray((d / rec).read_bytes())
            b[len(b) // 2] ^= 0x04
            (d / rec).write_bytes(bytes(b))

        out.append((f"flip manifest {rec}", flip_record))

    def copy_over(d, a=names[0], b=names[3]):  # the review's case: part 0 copied over part 3
        (d / b).write_bytes((d / a).read_bytes())

    def copy_both(d, a=names[1], b=names[2]):  # part and manifest copied over another pair
        (d / b).write_bytes((d / a).read_bytes())
        (d / b.replace(".parquet", ".json")).write_bytes((d / a.replace(".parquet", ".json")).read_bytes())

    def swap(d, a=names[1], b=names[4]):
        x, y = (d / a).read_bytes(), (d / b).read_bytes()
        (d / a).write_bytes(y)
        (d / b).write_bytes(x)

    out += [("copy 0 over 3", copy_over), ("copy part+manifest", copy_both), ("swap 1 4", swap)]
    for i, frac in enumerate((0.0, 0.1, 0.5, 0.9, 0.999)):
        name = names[i % len(names)]

        def truncate(d, name=name, frac=frac):
            b = (d / name).read_bytes()
            (d / name).write_bytes(b[: int(len(b) * frac)])

        out.append((f"truncate {name} to {frac}", truncate))

    def lose_manifest(d):
        (d / "manifest.json").unlink()

    def lose_part_manifest(d, name=names[2]):
        (d / name.replace(".parquet", ".json")).unlink()

    def extra_range(d, a=names[0]):  # a part of a range no batch had, overlapping others
        (d / "0000000000-0000000002.parquet").write_bytes((d / a).read_bytes())

    out += [("no study manifest", lose_manifest), ("no part manifest", lose_part_manifest), ("an overlapping part", extra_range)]
    return out


def test_the_parquet_fuzz_resume_never_gives_a_wrong_table_nor_a_false_full_disk(fuzz_parts, tmp_path, client):
    import shutil

    spec, clean, parts = fuzz_parts
    rng = np.random.default_rng(24)
    damages = _damages(parts, rng)
    assert sum(label.startswith("flip") for label, _ in damages) >= 40
    assert sum(not label.startswith("flip") for label, _ in damages) >= 10
    for i, (label, damage) in enumerate(damages):
        out = tmp_path / f"r{i}.parquet"
        shutil.copytree(parts, parts_dir(out))
        damage(parts_dir(out))
        try:
            result = run_study(spec, out, client=client, scheduler_label="local", resume=True, progress=False, task_seconds=1e-6)
        except InputError as exc:  # allowed: a one-line refusal, never a full-disk one
            assert "make room" not in str(exc) and len(str(exc).splitlines()) == 1, (label, exc)
            continue
        table = pq.read_table(out)
        assert same_table(table, clean), label  # never a duplicate, a gap or a changed value
        assert result.computed >= 1 or label in ("no study manifest", "an overlapping part"), (label, result)


def test_a_damaged_finished_table_is_named_damaged(fuzz_parts, tmp_path, client):
    spec, clean, _ = fuzz_parts
    out = tmp_path / "done.parquet"
    run_study(spec, out, client=client, scheduler_label="local", progress=False)
    pristine = out.read_bytes()
    rng = np.random.default_rng(7)
    named = 0
    for k in range(30):
        b = bytearray(pristine)
        b[int(rng.integers(len(b)))] ^= 1 << int(rng.integers(8))
        out.write_bytes(bytes(b))
        try:
            result = run_study(spec, out, client=client, resume=True, progress=False)
        except InputError as exc:
            assert "damaged" in str(exc) or "another study" in str(exc) or "not a robowing study table" in str(exc), exc
            assert "use --force" in str(exc)
            named += 1
            continue
        assert result.already_complete and same_table(pq.read_table(out), clean)  # a flip that changes nothing read
    assert named >= 10  # the rest flipped bytes no read depends on (statistics, names): the table read equals the clean one
    out.write_bytes(pristine[: len(pristine) // 2])
    with pytest.raises(InputError, match="damaged"):
        run_study(spec, out, client=client, resume=True, progress=False)


# -- resume semantics, the same for both engines ----------------------------------------------
def test_resume_on_a_finished_output_is_a_one_line_no_op_for_both_engines(fuzz_parts, tmp_path, capsys, client, monkeypatch):
    monkeypatch.chdir(tmp_path)
    protocol = _tiny_protocol(tmp_path)
    out = tmp_path / "s.mcap"
    assert cli(["sweep", "--protocol", protocol, "--out", out, "--quiet", "--workers", "1"], capsys)[0] == 0
    before = out.read_bytes()
    code, err, stdout = cli(["sweep", "--protocol", protocol, "--out", out, "--resume", "--quiet"], capsys)
    assert code == 0 and not err and len(stdout.strip().splitlines()) == 1 and "nothing to run" in stdout
    assert out.read_bytes() == before
    spec, _, _ = fuzz_parts
    table = tmp_path / "t.parquet"
    run_study(spec, table, client=client, progress=False)
    result = run_study(spec, table, client=client, resume=True, progress=False)
    assert result.already_complete and result.computed == 0


@pytest.mark.parametrize("command", ["sweep --protocol ci_reduced --out x.mcap", "study smoke --out x.parquet"])
def test_resume_with_force_is_refused_by_both_engines(command, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, err, _ = cli([*command.split(), "--resume", "--force"], capsys)
    one_line_error(code, err, "--resume and --force together")


def test_a_missing_study_manifest_does_not_force_force(fuzz_parts, tmp_path, client):
    import shutil

    spec, clean, parts = fuzz_parts
    out = tmp_path / "m.parquet"
    shutil.copytree(parts, parts_dir(out))
    (parts_dir(out) / "manifest.json").unlink()
    result = run_study(spec, out, client=client, scheduler_label="local", resume=True, progress=False)
    assert result.reused == spec.n_cells and result.computed == 0 and same_table(pq.read_table(out), clean)


# -- file kinds: inputs must be regular files ------------------------------------------------
@pytest.mark.parametrize(
    "argv",
    [
        ["sweep", "--protocol", "{f}", "--out", "x.mcap"], ["stability", "--species", "{f}"], ["wing", "--wing", "{f}"],
        ["check", "{f}"], ["study", "{f}", "--out", "x.parquet"], ["study", "smoke", "--out", "x.parquet", "--scheduler-file", "{f}"],
    ],
    ids=["sweep", "stability", "wing", "check", "study", "scheduler-file"],
)
@pytest.mark.parametrize("kind", ["fifo", "device", "directory"])
def test_an_input_that_is_not_a_regular_file_is_one_line_never_a_hang(argv, kind, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    if kind == "fifo":
        f = tmp_path / "fifo"
        os.mkfifo(f)  # no writer: an open() for reading would block forever
    elif kind == "device":
        f = Path("/dev/zero")
    else:
        f = tmp_path / "adir"
        f.mkdir()
    code, err, _ = cli([a.format(f=f) for a in argv], capsys)
    one_line_error(code, err, {"fifo": "a FIFO", "device": "a device", "directory": "a directory"}[kind])


# -- internal errors and contract items of the review -----------------------------------------
def test_a_study_seed_beyond_int64_is_one_line(tmp_path, capsys):
    spec = write_spec(tmp_path / "s.toml", seed=2**63)
    code, err, _ = cli(["study", spec, "--out", tmp_path / "x.parquet"], capsys)
    one_line_error(code, err, "seed", str(2**63 - 1))
    assert load_study(write_spec(tmp_path / "t.toml", seed=2**63 - 1)).seed == 2**63 - 1


def test_a_study_name_with_a_newline_is_refused(tmp_path, capsys):
    spec = write_spec(tmp_path / "s.toml", name="a\\nb")
    code, err, _ = cli(["study", spec, "--out", tmp_path / "x.parquet"], capsys)
    one_line_error(code, err, "printable")


@pytest.mark.parametrize("argv, fragment", [(["study", "smoke", "--out", "x.csv"], ".parquet"), (["recover", "in.mcap", "--out", "x.txt"], ".mcap")])
def test_study_and_recover_write_only_their_own_suffix(argv, fragment, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, err, _ = cli(argv, capsys)
    one_line_error(code, err, fragment)


def test_a_whole_number_field_can_be_a_grid(tmp_path):
    spec = load_study(write_spec(tmp_path / "s.toml", "n_symmetric = {start = 1, stop = 2, num = 2}"))
    assert [spec.cell(k).values["n_symmetric"] for k in range(spec.n_cells)] == [1, 2]
    assert all(isinstance(spec.cell(k).values["n_symmetric"], int) for k in range(spec.n_cells))


def test_validation_builds_a_bounded_number_of_cells_for_a_100000_value_list(tmp_path, monkeypatch):
    """Validation linear in the spec: each value is checked for its kind, the expensive cell
    set-up (the rig's envelope and sampling checks) runs for the extremes only."""
    from robowing.experiments.study import spec as spec_module

    calls = []
    real = spec_module._setup
    monkeypatch.setattr(spec_module, "_setup", lambda values, where: calls.append(where) or real(values, where))
    values = ", ".join(f"{0.3 + i * 1e-6:.7f}" for i in range(100_000))
    spec = load_study(write_spec(tmp_path / "big.toml", f"freq_hz = [{values}]"))
    assert spec.n_cells == 100_000
    assert len(calls) <= 4
    bad = values + ", -1.0"
    with pytest.raises(InputError, match=r"freq_hz = -1.0"):
        load_study(write_spec(tmp_path / "bad.toml", f"freq_hz = [{bad}]"))


def test_a_10000_run_protocol_is_refused_before_planning(tmp_path, capsys, monkeypatch):
    from robowing.experiments import protocol as protocol_module

    monkeypatch.setattr(protocol_module, "_plan", lambda *a, **k: pytest.fail("planned before refusing"))
    freqs = ", ".join(f"{0.4 + i * 1e-5:.5f}" for i in range(10_000))
    p = tmp_path / "p.toml"
    p.write_text(protocol_toml("big", 0, f'[[sweep]]\nname = "spin"\naxes = ["roll"]\nfreq_hz = [{freqs}]\nomega_deg_s = 4.0\n', n_symmetric=1))
    code, err, _ = cli(["sweep", "--protocol", p, "--out", tmp_path / "x.mcap"], capsys)
    one_line_error(code, err, "10000 runs need", "more than the 65535 one sweep file can hold")
    # The advice is the largest whole protocol that fits, from the message's own channel count.
    per_run, most = map(int, re.search(r"\((\d+) a run\).*at most (\d+) runs", err[0]).groups())
    assert most * per_run <= 65535 < (most + 1) * per_run


def test_a_study_estimated_over_the_threshold_needs_yes(tmp_path, capsys):
    from robowing.experiments.study.estimate import check_size, estimate_study

    big = write_spec(tmp_path / "big.toml", "freq_hz = {start = 0.4, stop = 0.5, num = 1000000}")
    code, err, _ = cli(["study", big, "--out", tmp_path / "x.parquet", "--workers", "2"], capsys)
    one_line_error(code, err, "1000000 cells", "estimated", "give --yes")
    assert not parts_dir(tmp_path / "x.parquet").exists()
    spec = load_study(big)
    est = estimate_study(spec, 2)
    warned = []
    check_size(spec, est, True, warned.append)
    assert len(warned) == 1 and warned[0].startswith("warning:")
    small = load_study(write_spec(tmp_path / "small.toml"))
    check_size(small, estimate_study(small, 1), False, pytest.fail)  # two cells: no word


def test_the_estimate_is_the_order_of_the_measured_cost(client, tmp_path):
    """Estimated within a factor 5 of a cell's measured compute time (cost model constants)."""
    from robowing.experiments.study.estimate import estimate_study

    spec = load_study(write_spec(tmp_path / "s.toml", "freq_hz = [0.4, 0.5]"))
    result = run_study(spec, tmp_path / "e.parquet", client=client, progress=False)
    est = estimate_study(spec, 1)
    assert 0.2 < est.cpu_s / result.compute_s < 5, (est.cpu_s, result.compute_s)


def test_stability_virtual_for_a_species_at_1_hz_is_not_an_internal_error():
    """The measurement window ended 4e-12 s past the last sample (a few ulps at 1.7e4 s)."""
    from robowing.kinematics.stroke_average import window_mean

    t = np.linspace(0.0, 16628.329402041974, 11)
    assert window_mean(t, np.ones(11), 11085.552934694651, 16628.329402041978) == pytest.approx(1.0)
    with pytest.raises(ValueError):
        window_mean(t, np.ones(11), 0.0, 16628.33)


@pytest.mark.parametrize("argv", [["fit", "{long}.mcap"], ["fit", "{sweep}", "--json", "{long}.json"], ["sweep", "--protocol", "ci_reduced", "--out", "{long}.mcap"], ["view", "{long}.mcap"]])
def test_names_over_255_bytes_are_one_line(argv, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    sweep = tmp_path / "s.mcap"
    sweep.write_bytes(b"")
    code, err, _ = cli([a.format(long="a" * 300, sweep=sweep) for a in argv], capsys)
    one_line_error(code, err)


def test_a_path_with_a_newline_is_printed_escaped(tmp_path, capsys):
    code, err, _ = cli(["fit", str(tmp_path / "a\nb.mcap")], capsys)
    one_line_error(code, err, "a\\nb.mcap")
    assert one_line("x\ny\tz") == "x\\ny\\tz" and one_line("plain …") == "plain …"


def _flight_log(path: Path) -> Path:
    from mcap.writer import Writer

    with open(path, "wb") as f:
        w = Writer(f)
        w.start(profile="robowing", library="test")
        w.add_metadata("robowing.flight", {"format": "robowing-flight/1"})
        w.finish()
    return path


@pytest.mark.parametrize("argv", [["view", "{f}", "--save", "x.rrd"], ["fit", "{f}"], ["recover", "{f}", "--out", "r.mcap"]])
def test_a_flight_log_is_named_a_flight_log_not_a_damaged_sweep(argv, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    f = _flight_log(tmp_path / "fl.mcap")
    code, err, _ = cli([a.format(f=f) for a in argv], capsys)
    one_line_error(code, err, "a flight log")
    assert "damaged" not in err[0]


def _kill_the_victim(condition, run_id, seed, settings):
    """A run function whose worker is SIGKILLed (the OOM killer's way) on the run named by
    ``$ROBOWING_TEST_VICTIM``."""
    from robowing.experiments.sweep import measure_run

    if run_id == os.environ.get("ROBOWING_TEST_VICTIM"):
        os.kill(os.getpid(), signal.SIGKILL)
    return measure_run(condition, run_id, seed, settings)


def test_a_sweep_worker_killed_is_one_line_keeps_the_parts_and_resume_finishes(tmp_path, capsys, monkeypatch):
    from robowing.experiments import sweep as sweep_module
    from robowing.experiments.protocol import load_protocol

    protocol = _tiny_protocol(tmp_path)
    monkeypatch.setenv("ROBOWING_TEST_VICTIM", load_protocol(protocol).run_ids[1])
    _kill_the_victim.channel_names = sweep_module.measure_run.channel_names
    monkeypatch.setattr(sweep_module, "run_sweep", partial(sweep_module.run_sweep, run_fn=_kill_the_victim, in_flight=1))
    out = tmp_path / "k.mcap"
    code, err, _ = cli(["sweep", "--protocol", protocol, "--out", out, "--workers", "1", "--quiet"], capsys)
    one_line_error(code, err, "a worker process died", "1 of 2 runs kept", "--resume", status=1)
    monkeypatch.delenv("ROBOWING_TEST_VICTIM")  # the same run function (the parts' identity), no victim now
    code, err, stdout = cli(["sweep", "--protocol", protocol, "--out", out, "--resume", "--quiet", "--workers", "1"], capsys)
    assert code == 0 and "1 from earlier parts" in stdout, err


def test_a_failing_cell_and_killed_workers_are_one_line(tmp_path, capsys):
    """A study task that fails on its worker: Dask's "Compute Failed" block and the scheduler's
    ERROR lines stay off the terminal; the study's own report is one line."""
    import subprocess
    import sys

    # Three dimensions whose unchecked corner (first n_measured, last freq and omega: cell 3)
    # tilts the plane past the apparatus' 45°: every checked combination passes, that cell fails.
    spec = write_spec(tmp_path / "s.toml", "n_measured = [2, 1]\nfreq_hz = [0.4, 0.2]\nomega_deg_s = [8.0, 14.0]")
    loaded = load_study(spec)
    bad = [k for k in range(loaded.n_cells) if _tilt_fails(loaded, k)]
    assert bad == [3], bad
    proc = subprocess.run(
        [sys.executable, "-m", "robowing", "study", str(spec), "--out", str(tmp_path / "f.parquet"), "--workers", "1", "--quiet"],
        capture_output=True, text=True, timeout=300, cwd=tmp_path,
    )  # fmt: skip
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode in (1, 2) and len(lines) == 1, proc.stderr
    assert "internal error" not in lines[0] and "tilt" in lines[0]


def _tilt_fails(spec, key) -> bool:
    from robowing.experiments.protocol import PlannedRun, _check_envelopes

    setup = spec.setup(spec.cell(key))
    runs = tuple(PlannedRun(i, f"r{i}", c) for i, c in enumerate(setup.pair("roll")))
    try:
        _check_envelopes(runs, setup.wing, "x")
    except InputError:
        return True
    return False


def test_stability_virtual_at_1_hz_through_the_command_is_one_line_at_most(tmp_path, capsys):
    """The review's case end to end: a species flapping at 1 Hz with --virtual."""
    from robowing.kinematics.config import data_dir

    text = (data_dir() / "species" / "drosophila.toml").read_text()
    species = tmp_path / "slow.toml"
    species.write_text(text.replace("wingbeat_frequency_hz = { value = 218.0", "wingbeat_frequency_hz = { value = 1.0"))
    code, err, _ = cli(["stability", "--species", species, "--virtual", "--no-sensitivity", "--quiet"], capsys)
    assert code in (0, 2) and len(err) <= 1 and not any("internal error" in e for e in err), err


def test_fit_of_an_x_only_sweep_draws_its_figures_without_a_warning(tmp_path, capsys):
    import warnings

    p = tmp_path / "x.toml"
    p.write_text(protocol_toml("xonly", 0, '[[sweep]]\nname = "push"\naxes = ["x"]\nfreq_hz = 0.4\nadvance_ratio = [-0.1, 0.1]\n', n_symmetric=1))
    out = tmp_path / "x.mcap"
    assert cli(["sweep", "--protocol", p, "--out", out, "--quiet", "--workers", "1"], capsys)[0] == 0
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        code, err, _ = cli(["fit", out, "--figures", tmp_path / "figs", "--quiet"], capsys)
    assert code == 0 and not err, err  # --quiet: no stage line, and no warning either
    assert not [w for w in caught if "constrained_layout" in str(w.message)]


def test_view_keeps_reruns_own_log_lines_off_stderr_unless_asked(monkeypatch):
    """rerun's Rust logger printed ERROR/WARN lines around our one on a full disk (checked by
    hand on a 64 kB tmpfs: one line now); the command turns it off unless RUST_LOG is set."""
    from robowing.analysis import view as rerun_view
    from robowing.cli import view_command

    class Stop(Exception):
        pass

    def stop(*a, **k):
        raise Stop

    monkeypatch.setattr(rerun_view, "write_view", stop)
    args = type("Args", (), {"sweep": "x.mcap", "run": None, "axis": None, "freq": None, "omega": None, "save": "x.rrd"})()
    for given, expected in ((None, "off"), ("debug", "debug")):
        if given is None:
            monkeypatch.delenv("RUST_LOG", raising=False)
        else:
            monkeypatch.setenv("RUST_LOG", given)
        with pytest.raises(Stop):
            view_command.run(args)
        assert os.environ["RUST_LOG"] == expected
