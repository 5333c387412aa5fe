"""The README's Python example runs as written."""

import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_python_example_runs():
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), re.S)
    assert blocks, "the README has a Python example"
    namespace: dict = {}
    exec(compile(blocks[0], str(README), "exec"), namespace)
    assert namespace["scores"].fitness.shape == (8,)


def test_readme_python_example_simulates_the_task_on_its_own_servos():
    """The example's limbo is limbo-v3: its episodes run on the capped high-gain servos
    the task is defined on, and are judged torque feasible by them."""
    namespace: dict = {}
    exec(compile(re.findall(r"```python\n(.*?)```", README.read_text(), re.S)[0], str(README), "exec"), namespace)
    result, scores, model = namespace["result"], namespace["scores"], namespace["model"]
    assert namespace["task"].version == 3 and result.servo == "high_gain"
    physics = namespace["scenario"].physics
    assert physics.high_gain_effort_limit and physics.high_gain_velocity_limit
    assert all(m["torque_feasible"] for m in scores.metrics)  # capped motors, no range stop
    assert (result.peak_torque <= model.effort[None, :] + 1e-9).all()
