"""The command line and the workflow's wiring."""

from __future__ import annotations

import subprocess
import sys

import cardiocal
from cardiocal.cli import main


def test_version(capsys):
    try:
        main(["--version"])
    except SystemExit as exit_:
        assert exit_.code == 0
    assert capsys.readouterr().out.strip() == f"cardiocal {cardiocal.__version__}"


def test_synth_is_deterministic(tmp_path, repo_root):
    truth = repo_root / "data" / "truth" / "truth.yaml"
    for run in ("one", "two"):
        assert (
            main(
                ["synth", "--truth", str(truth), "--out", str(tmp_path / run), "--stage", "markers"]
            )
            == 0
        )
    for path in sorted((tmp_path / "one").rglob("*.*")):
        twin = tmp_path / "two" / path.relative_to(tmp_path / "one")
        assert path.read_bytes() == twin.read_bytes(), path.name


def test_synth_matches_the_shipped_data(tmp_path, repo_root):
    """The committed data/raw/markers files are exactly what `cardiocal synth` writes."""
    main(
        [
            "synth",
            "--truth",
            str(repo_root / "data/truth/truth.yaml"),
            "--out",
            str(tmp_path),
            "--stage",
            "markers",
        ]
    )
    for path in sorted((tmp_path / "markers").iterdir()):
        assert path.read_bytes() == (repo_root / "data/raw/markers" / path.name).read_bytes(), (
            path.name
        )


def test_rules_are_snakefmt_formatted(repo_root):
    result = subprocess.run(
        [sys.executable, "-m", "snakefmt", "--check", "workflow/Snakefile", "workflow/rules"],
        cwd=repo_root,
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stderr[-2000:]


def synth_markers(repo_root, out, *extra, truth=None):
    return main(
        [
            "synth",
            "--truth",
            str(truth or repo_root / "data/truth/truth.yaml"),
            "--out",
            str(out),
            "--stage",
            "markers",
            *extra,
        ]
    )


def test_synth_refuses_to_overwrite_a_users_edited_file(tmp_path, repo_root, capsys):
    """An edited file survives, with one line naming it; --force replaces it and says so."""
    assert synth_markers(repo_root, tmp_path) == 0
    cameras = tmp_path / "markers" / "cameras.yaml"
    tracks = tmp_path / "markers" / "case_A.csv"
    edited = cameras.read_text().replace("scale_mm_per_px: 0.2", "scale_mm_per_px: 0.21", 1)
    cameras.write_text(edited)
    tracks_before = tracks.read_bytes()
    capsys.readouterr()
    assert synth_markers(repo_root, tmp_path) == 2
    error = capsys.readouterr().err.strip().splitlines()
    assert (
        len(error) == 1
        and (
            "markers/cameras.yaml: not written by cardiocal synth, or edited since; nothing was "
            "written"
        )
        in error[0]
    ), error
    assert cameras.read_text() == edited and tracks.read_bytes() == tracks_before
    assert synth_markers(repo_root, tmp_path) == 2  # refused again: the manifest was not touched
    assert synth_markers(repo_root, tmp_path, "--force") == 0
    out = capsys.readouterr().out
    assert (
        f"[markers] replaced a file it did not write {cameras}" in out
        and f"[markers] replaced {tracks}" in out
    )
    assert "scale_mm_per_px: 0.2\n" in cameras.read_text()
    assert (
        synth_markers(repo_root, tmp_path) == 0
    )  # its own files, unchanged since: replaced freely


def test_synth_checks_every_stage_name_before_writing(tmp_path, repo_root, capsys):
    code = main(
        [
            "synth",
            "--truth",
            str(repo_root / "data/truth/truth.yaml"),
            "--out",
            str(tmp_path / "out"),
            "--stage",
            "markers",
            "--stage",
            "marker",
        ]
    )
    assert code == 2 and "unknown synth stage 'marker'" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_synth_finds_the_truth_run_next_to_the_truth_file(tmp_path, repo_root, capsys, monkeypatch):
    """Run from another folder it writes the same files; a truth file without its truth run is an
    error naming the missing file, not tracks without markers 1-4."""
    monkeypatch.chdir(tmp_path)
    assert synth_markers(repo_root, tmp_path / "elsewhere") == 0
    for name in ("cameras.yaml", "case_A.csv", "case_B.csv"):
        assert (tmp_path / "elsewhere" / "markers" / name).read_bytes() == (
            repo_root / "data/raw/markers" / name
        ).read_bytes(), name
    lonely = tmp_path / "lonely" / "truth.yaml"
    lonely.parent.mkdir()
    lonely.write_text((repo_root / "data/truth/truth.yaml").read_text())
    capsys.readouterr()
    assert synth_markers(repo_root, tmp_path / "out", truth=lonely) == 2
    error = capsys.readouterr().err.strip()
    assert (
        "lonely/truth_run/case_A_positions.csv: missing: the truth run of the surface markers"
        in error
    ), error
    assert not list((tmp_path / "out").rglob("*.csv"))


def test_the_shipped_raw_data_are_in_synths_manifest(repo_root):
    """data/raw's manifest lists every shipped raw file with its bytes' hash, so that `cardiocal
    synth` may rewrite them and refuses a user's edit of one."""
    from cardiocal.io import sha256_file
    from cardiocal.io.manifest import read_manifest

    raw = repo_root / "data" / "raw"
    manifest = read_manifest(raw)
    shipped = sorted(
        p.relative_to(raw).as_posix()
        for p in raw.rglob("*")
        if p.is_file() and p.name != "README.md" and not p.name.startswith(".")
    )
    assert sorted(manifest) == shipped
    assert all(manifest[name] == sha256_file(raw / name) for name in shipped)


def test_verify_checks_its_names_and_refuses_to_overwrite_a_users_file(
    tmp_path, capsys, monkeypatch
):
    """`cardiocal verify` (here with a stand-in verification, the real ones take minutes)
    rejects an unknown name before running any, keeps a file it did not write unless --force, and
    replaces its own files freely."""
    import json

    from cardiocal.verification import verify

    def standin(folder):
        path = folder / "standin.json"
        path.write_text(json.dumps({"error": 0.0}) + "\n")
        return path

    monkeypatch.setattr(verify, "VERIFICATIONS", {"standin": standin})
    out = tmp_path / "verification"
    assert main(["verify", "standin", "nonesuch", "--out", str(out)]) == 2
    assert "unknown verification 'nonesuch'" in capsys.readouterr().err and not out.exists()
    assert main(["verify", "--out", str(out)]) == 0
    assert main(["verify", "--out", str(out)]) == 0  # its own file: replaced freely
    (out / "standin.json").write_text("a user's notes\n")
    capsys.readouterr()
    assert main(["verify", "--out", str(out)]) == 2
    error = capsys.readouterr().err.strip().splitlines()
    assert (
        len(error) == 1
        and "standin.json: not written by cardiocal verify, or edited since; nothing was written"
        in error[0]
    ), error
    assert (out / "standin.json").read_text() == "a user's notes\n"
    assert main(["verify", "--out", str(out), "--force"]) == 0
    assert "[verify standin] replaced a file it did not write" in capsys.readouterr().out
    assert json.loads((out / "standin.json").read_text()) == {"error": 0.0}
