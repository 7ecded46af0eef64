"""The incremental trace: whole chunks survive a kill, close merges them bit for bit."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import numpy as np
import pyarrow.parquet as pq
import pytest

import sortie.runner.record.trace_writer as trace_writer
from sortie.runner.record.trace_writer import TraceColumns, TraceWriter, read_trace

COLUMNS = ("time_s", "aero/alpha-deg", "velocities/q-rad_sec", "fcs/elevator-pos-deg")


def sample_rows(n: int) -> np.ndarray:
    """Rows whose values exercise float64 exactly: NaN, ±inf, -0.0, subnormals, many digits."""
    rng = np.random.default_rng(7)
    rows = rng.normal(size=(n, len(COLUMNS))) * 10.0 ** rng.integers(-300, 300, size=(n, len(COLUMNS)))
    rows[:, 0] = np.arange(n) / 50.0
    specials = [np.nan, np.inf, -np.inf, -0.0, 5e-324, np.finfo(float).max]
    rows[: len(specials), 1] = specials[:n]
    return rows


def assert_bit_identical(frame, rows: np.ndarray) -> None:
    assert list(frame.columns) == list(COLUMNS)
    assert all(dtype == np.float64 for dtype in frame.dtypes)
    np.testing.assert_array_equal(frame.to_numpy().view(np.uint64), rows.view(np.uint64))


def final_parts(run_dir):
    return sorted(path.name for path in (run_dir / "trace.parts").iterdir())


def test_close_merges_every_row_bit_identically(tmp_path):
    rows = sample_rows(2 * 100 + 37)
    run_dir = tmp_path / "run"
    writer = TraceWriter(run_dir, COLUMNS, rows_per_chunk=100)
    for row in rows:
        writer.append(row.tolist())
    assert writer.rows_written == len(rows)

    path = writer.close()

    assert path == run_dir / "trace.parquet"
    assert writer.run_dir == run_dir and writer.columns == list(COLUMNS)
    assert_bit_identical(pq.read_table(path).to_pandas(), rows)
    assert_bit_identical(read_trace(run_dir), rows)
    assert sorted(p.name for p in run_dir.iterdir()) == ["trace.parquet"]  # no chunks, no temp files


def test_killed_process_keeps_every_flushed_chunk(tmp_path):
    run_dir = tmp_path / "run"
    script = textwrap.dedent(
        f"""
        import os, sys
        sys.path.insert(0, {os.path.dirname(__file__)!r})
        from pathlib import Path
        from test_trace_writer import COLUMNS, sample_rows
        from sortie.runner.record.trace_writer import TraceWriter
        writer = TraceWriter(Path({str(run_dir)!r}), COLUMNS, rows_per_chunk=100)
        for row in sample_rows(345):
            writer.append(row.tolist())
        os._exit(0)  # killed: no close, no finalisers
        """
    )
    subprocess.run([sys.executable, "-c", script], check=True, timeout=120)

    assert not (run_dir / "trace.parquet").exists()
    assert final_parts(run_dir) == ["part-000001.parquet", "part-000002.parquet", "part-000003.parquet"]
    assert_bit_identical(read_trace(run_dir), sample_rows(345)[:300])  # the 45 buffered rows are lost


def test_dropped_writer_keeps_flushed_chunks(tmp_path):
    rows = sample_rows(250)
    writer = TraceWriter(tmp_path, COLUMNS, rows_per_chunk=100)
    for row in rows:
        writer.append(row)
    del writer

    assert not (tmp_path / "trace.parquet").exists()
    assert_bit_identical(read_trace(tmp_path), rows[:200])


def test_chunks_are_written_under_a_temporary_name_then_renamed(tmp_path, monkeypatch):
    calls = []
    real_fsync, real_replace = os.fsync, os.replace
    monkeypatch.setattr(os, "fsync", lambda fd: (calls.append(("fsync", fd)), real_fsync(fd))[1])
    monkeypatch.setattr(os, "replace", lambda src, dst: (calls.append(("replace", src, dst)), real_replace(src, dst))[1])

    writer = TraceWriter(tmp_path, COLUMNS, rows_per_chunk=10)
    for row in sample_rows(10):
        writer.append(row)

    replaces = [call for call in calls if call[0] == "replace"]
    assert len(replaces) == 1
    _, src, dst = replaces[0]
    assert dst == tmp_path / "trace.parts" / "part-000001.parquet"
    assert os.path.dirname(src) == str(dst.parent)
    assert os.path.basename(src).startswith(".part-000001.parquet.") and src.endswith(".tmp")
    assert not [call for call in calls if call[0] == "fsync"]  # a chunk survives a kill without it

    writer.close()  # a single whole chunk is renamed into place: the trace is never half-written
    _, src, dst = [call for call in calls if call[0] == "replace"][-1]
    assert dst == tmp_path / "trace.parquet"
    assert src == tmp_path / "trace.parts" / "part-000001.parquet"
    assert not [call for call in calls if call[0] == "fsync"]  # nor the trace: kill-safe without it


def test_the_chunk_by_chunk_merge_equals_one_whole_chunk(tmp_path):
    rows = sample_rows(1000)
    chunked, whole = TraceWriter(tmp_path / "chunked", COLUMNS, rows_per_chunk=7), TraceWriter(tmp_path / "whole", COLUMNS)
    for row in rows:
        chunked.append(row)
        whole.append(row)
    chunked.close()
    whole.close()
    merged = pq.ParquetFile(tmp_path / "chunked" / "trace.parquet")
    assert merged.metadata.num_row_groups == -(-1000 // 7)  # merged chunk by chunk: one row group each
    assert merged.schema_arrow.equals(pq.read_schema(tmp_path / "whole" / "trace.parquet"), check_metadata=True)
    assert_bit_identical(read_trace(tmp_path / "chunked"), rows)
    np.testing.assert_array_equal(read_trace(tmp_path / "chunked").to_numpy().view(np.uint64),
                                  read_trace(tmp_path / "whole").to_numpy().view(np.uint64))


def test_trace_columns_reads_one_column_as_the_whole_read_does(tmp_path):
    rows = sample_rows(250)
    writer = TraceWriter(tmp_path, COLUMNS, rows_per_chunk=100)
    for row in rows:
        writer.append(row)
    writer.close()
    with TraceColumns(tmp_path / "trace.parquet") as columns:
        assert columns.columns == list(COLUMNS) and len(columns) == 250
        for index, name in enumerate(COLUMNS):
            np.testing.assert_array_equal(columns[name].view(np.uint64), rows[:, index].view(np.uint64))
        with pytest.raises(KeyError):
            columns["velocities/mach"]


def test_several_chunks_are_merged_under_a_temporary_name(tmp_path, monkeypatch):
    calls = []
    real_replace = os.replace
    monkeypatch.setattr(os, "replace", lambda src, dst: (calls.append((src, dst)), real_replace(src, dst))[1])
    writer = TraceWriter(tmp_path, COLUMNS, rows_per_chunk=4)
    for row in sample_rows(10):
        writer.append(row)
    writer.close()
    src, dst = calls[-1]
    assert dst == tmp_path / "trace.parquet"
    assert os.path.basename(src).startswith(".trace.parquet.") and src.endswith(".tmp")
    assert len(read_trace(tmp_path)) == 10


def test_rows_are_flushed_after_the_wall_clock_interval(tmp_path):
    writer = TraceWriter(tmp_path, COLUMNS, rows_per_chunk=10**6, flush_interval_s=0.0)
    for row in sample_rows(64):
        writer.append(row)
    assert len(list((tmp_path / "trace.parts").glob("part-*.parquet"))) == 1  # without reaching rows_per_chunk
    writer.close()


def test_a_chunk_that_fails_mid_write_never_takes_the_final_name(tmp_path, monkeypatch):
    def write_half_then_fail(table, file, **kwargs):
        file.write(b"PAR1 half a chunk")
        raise OSError("disk full")

    writer = TraceWriter(tmp_path, COLUMNS, rows_per_chunk=5)
    monkeypatch.setattr(trace_writer.pq, "write_table", write_half_then_fail)
    rows = sample_rows(5)
    for row in rows[:4]:
        writer.append(row)
    with pytest.raises(OSError, match="disk full"):
        writer.append(rows[4])

    assert final_parts(tmp_path) == []  # neither a part nor a temporary file is left
    with pytest.raises(FileNotFoundError, match="no complete chunk"):
        read_trace(tmp_path)

    monkeypatch.undo()
    assert writer.rows_written == 5  # the rows stay buffered and go out with the next flush
    writer.close()
    assert_bit_identical(read_trace(tmp_path), rows)


def test_context_manager_keeps_the_data_when_the_run_raises(tmp_path):
    rows = sample_rows(23)
    with pytest.raises(RuntimeError, match="diverged"):
        with TraceWriter(tmp_path, COLUMNS, rows_per_chunk=10) as writer:
            for row in rows:
                writer.append(row)
            raise RuntimeError("diverged")

    assert writer.closed
    assert not (tmp_path / "trace.parts").exists()
    assert_bit_identical(pq.read_table(tmp_path / "trace.parquet").to_pandas(), rows)


def test_flush_writes_a_partial_chunk_and_numbering_continues(tmp_path):
    rows = sample_rows(7)
    writer = TraceWriter(tmp_path, COLUMNS, rows_per_chunk=4)
    for row in rows[:3]:
        writer.append(row)
    writer.flush()
    writer.flush()  # nothing buffered: no empty chunk
    assert final_parts(tmp_path) == ["part-000001.parquet"]
    for row in rows[3:]:
        writer.append(row)
    assert final_parts(tmp_path) == ["part-000001.parquet", "part-000002.parquet"]
    assert_bit_identical(read_trace(tmp_path), rows)


def test_close_is_idempotent_and_append_after_close_fails(tmp_path):
    writer = TraceWriter(tmp_path, COLUMNS)
    writer.append([0.0, 1.0, 2.0, 3.0])
    path = writer.close()
    before = path.read_bytes()

    assert writer.close() == path
    assert path.read_bytes() == before
    with pytest.raises(ValueError, match="closed"):
        writer.append([0.02, 1.0, 2.0, 3.0])


def test_a_run_without_rows_still_gets_a_trace_with_its_columns(tmp_path):
    TraceWriter(tmp_path, COLUMNS).close()
    frame = read_trace(tmp_path)
    assert list(frame.columns) == list(COLUMNS)
    assert len(frame) == 0


@pytest.mark.parametrize(
    "columns, message",
    [
        pytest.param((), "first column must be 'time_s'", id="empty"),
        pytest.param(("aero/alpha-deg", "time_s"), "first column must be 'time_s'", id="time-not-first"),
        pytest.param(("time_s", "aero/alpha-deg", "aero/alpha-deg"), "appears twice", id="duplicate"),
        pytest.param(("time_s", ""), "non-empty strings", id="empty-name"),
    ],
)
def test_invalid_columns_are_refused(tmp_path, columns, message):
    with pytest.raises(ValueError, match=message):
        TraceWriter(tmp_path, columns)


@pytest.mark.parametrize("row", [pytest.param([1.0], id="one-value-would-broadcast"), pytest.param([1.0] * 5, id="too-many")])
def test_a_row_of_the_wrong_length_is_refused(tmp_path, row):
    writer = TraceWriter(tmp_path, COLUMNS)
    with pytest.raises(ValueError, match="4 columns"):
        writer.append(row)
    assert writer.rows_written == 0


def test_a_folder_with_a_trace_is_not_reused(tmp_path):
    TraceWriter(tmp_path, COLUMNS).close()
    with pytest.raises(FileExistsError, match="trace.parquet"):
        TraceWriter(tmp_path, COLUMNS)


def test_a_folder_with_chunks_of_a_killed_run_is_not_reused(tmp_path):
    writer = TraceWriter(tmp_path, COLUMNS, rows_per_chunk=1)
    writer.append([0.0, 1.0, 2.0, 3.0])
    del writer
    with pytest.raises(FileExistsError, match="trace.parts"):
        TraceWriter(tmp_path, COLUMNS)
    assert len(read_trace(tmp_path)) == 1  # the killed run's data is untouched


def test_read_trace_without_a_trace_says_so(tmp_path):
    with pytest.raises(FileNotFoundError, match="neither trace.parquet nor trace.parts"):
        read_trace(tmp_path)


def test_read_trace_prefers_the_merged_file_to_leftover_chunks(tmp_path):
    rows = sample_rows(6)
    writer = TraceWriter(tmp_path, COLUMNS, rows_per_chunk=3)
    for row in rows:
        writer.append(row)
    writer.close()
    # as if killed after the merge but before trace.parts/ was removed: a stale chunk remains
    (tmp_path / "trace.parts").mkdir()
    pq.write_table(pq.read_table(tmp_path / "trace.parquet").slice(0, 1), tmp_path / "trace.parts" / "part-000001.parquet")
    assert_bit_identical(read_trace(tmp_path), rows)
