"""The helper scripts of scripts/ that read stored results."""

import importlib.util
import json
from pathlib import Path

SCRIPTS = Path(__file__).resolve().parents[1] / "scripts"


def _load(name):
    spec = importlib.util.spec_from_file_location(name, SCRIPTS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_limbo_bests_tells_a_posture_from_a_bow_seed_by_seed(tmp_path, capsys):
    limbo_bests = _load("limbo_bests")
    kinds = {0: ({"limbo_posture": True, "clears_bar": True, "trunk_lean_back_deg": 45.0}, False),
             1: ({"limbo_posture": False, "clears_bar": True, "trunk_lean_back_deg": -70.0}, False),
             2: ({"limbo_posture": False, "clears_bar": False, "trunk_lean_back_deg": 10.0}, False),
             3: ({"limbo_posture": False, "clears_bar": False, "trunk_lean_back_deg": 5.0}, True)}
    for seed, (metrics, fell) in kinds.items():
        run = tmp_path / "study" / "runs" / "v2" / f"limbo-v2-seed{seed}"
        run.mkdir(parents=True)
        entry = {"fitness": 170.0 + seed, "fell": fell, "metrics": {**metrics, "highest_point_cm": 39.0}}
        (run / "best.json").write_text(json.dumps({"algorithms": {"ga": entry}}))
    assert [limbo_bests.classify(m, f) for m, f in kinds.values()] == ["posture", "bow", "standing", "fell"]
    assert limbo_bests.main([str(tmp_path / "study")]) == 0
    text = capsys.readouterr().out
    assert "| 1 | bow: F 171.0, lean -70°, top 39.0 cm |" in text
    assert "bow 1, fell 1, posture 1, standing 1" in text
