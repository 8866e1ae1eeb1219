"""The command line runs end to end."""

from setnmpc.cli import main


def test_demo_writes_a_figure(tmp_path, capsys):
    out = tmp_path / "demo.png"
    assert main(["demo", "--out", str(out)]) == 0
    assert out.stat().st_size > 10_000
    assert "step 6" in capsys.readouterr().out
