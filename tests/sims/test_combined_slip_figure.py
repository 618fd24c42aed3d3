"""The combined-slip figure of docs/tyre-model.md (sims/viz/combined_slip.py)."""

from __future__ import annotations

from sims.viz.combined_slip import FILE_NAME, plot_combined_slip


def test_plot_combined_slip_writes_a_png(tmp_path):
    path = plot_combined_slip(tmp_path / "figures")
    assert path == tmp_path / "figures" / FILE_NAME
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000
