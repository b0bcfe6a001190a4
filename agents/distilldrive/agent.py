"""Closed-loop agents for the trained DistillDrive teacher and the ego-MLP baseline."""

from __future__ import annotations

import dataclasses
import functools
import os
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, TypeVar

import numpy as np

from simbench.agent import Agent, AgentInput
from simbench.checkpoints import load_metadata, load_state
from simbench.control import Plan
from simbench.errors import UserError
from simbench.observe.bev import BevConfig
from simbench.observe.structured import StructuredObservation

if TYPE_CHECKING:
    import torch

TRAINING_ONLY = ("qnets.", "adapter.")  # prefixes of tensors a weights file keeps for further training
WEIGHTS = Path(str(resources.files("agents") / "weights"))  # shipped as package data
# The shipped `teacher` and `student` load these files instead when set (a DAgger round's driver, say).
TEACHER_WEIGHTS_VARIABLE = "SIMBENCH_TEACHER_WEIGHTS"
STUDENT_WEIGHTS_VARIABLE = "SIMBENCH_STUDENT_WEIGHTS"
A = TypeVar("A", bound=Agent)


def load_weights(path: Path) -> tuple[dict, dict]:
    """State dict and trainer metadata of a safetensors file (no code is executed on load)."""
    return load_state(path), load_metadata(path)


@functools.cache
def student_raster() -> BevConfig:
    """The raster the shipped student was trained on (its weights' metadata): what the agents that are
    limited to the student's view see. Read once per process, not at every episode's agent."""
    return BevConfig(**load_metadata(WEIGHTS / StudentAgent.weights_file)["bev"])


def load_model(path: Path):
    """The Teacher, Student or EgoMLP (by the file's metadata ``kind``) in eval mode, and the trainer metadata.
    Training-only tensors in the file (the Q networks, a checkpoint's adapter) are left out."""
    from agents.distilldrive.model import EgoMLP, Teacher, TeacherConfig
    from agents.distilldrive.student import Student, StudentConfig

    state, metadata = load_weights(path)
    kind = metadata.get("kind")
    if kind == "ego-mlp":
        model = EgoMLP(int(metadata.get("hidden", 128)))
    elif kind == "teacher":
        model = Teacher(TeacherConfig(**metadata["model"]), state["planner.anchors"])
    elif kind == "student":
        model = Student(StudentConfig(**metadata["model"]), state["planner.anchors"], metadata["bev"]["size"])
    else:
        raise UserError(f"{path}: not a teacher, student or ego-mlp weights file (its metadata 'kind' is {kind!r})")
    model.load_state_dict({k: v for k, v in state.items() if not k.startswith(TRAINING_ONLY)})
    return model.eval(), metadata


def _batch(structured) -> dict:
    import torch

    fields = ("agents", "agent_mask", "lanes", "lane_mask", "lane_types", "ego_history")
    return {name: torch.from_numpy(np.asarray(getattr(structured, name)))[None] for name in fields}


class TeacherAgent(Agent):
    """The privileged DistillDrive teacher: structured scene in, the best mode of the command out."""

    name = "teacher"
    inputs = frozenset({"structured", "status"})
    weights_file = "teacher.safetensors"
    rescore = False

    def __init__(self) -> None:
        import torch

        torch.set_num_threads(1)
        shipped = self.weights_file == TeacherAgent.weights_file
        override = os.environ.get(TEACHER_WEIGHTS_VARIABLE) if shipped else None
        self.model, _ = load_model(Path(override or WEIGHTS / self.weights_file))

    def act(self, observation: AgentInput) -> Plan:
        import torch

        with torch.no_grad():
            out = self.model(_batch(observation.structured))
        modes = out["trajectories"][0].numpy().astype(float)
        scores = out["logits"][0].softmax(-1).numpy().astype(float)
        return Plan(self.choose(modes, out["logits"][0], observation), modes=modes, mode_scores=scores)

    def choose(self, modes: np.ndarray, logits: torch.Tensor, observation: AgentInput) -> np.ndarray:
        """The plan's poses [8, 3] from the 18 modes [18, 8, 3] and their logits (a torch tensor [18]): the
        best mode of the command, or the rescore's pick. The one place a selection rule plugs in."""
        import torch

        from agents.distilldrive.rescore import select_mode
        from agents.distilldrive.train import select_modes
        from agents.distilldrive.vocab import command_modes

        command = int(observation.command)
        if self.rescore:
            candidates = np.arange(len(logits))[command_modes(command)]
            return modes[select_mode(modes, logits.numpy().astype(float), candidates, observation.structured)]
        return modes[int(select_modes(logits[None], torch.tensor([command]))[0])]


class TeacherRescoreAgent(TeacherAgent):
    """The shipped teacher choosing among its modes with SparseDrive's collision-aware rescore and a
    drivable-area check (agents/distilldrive/rescore.py)."""

    name = "teacher-rescore"
    rescore = True


class TeacherRasterViewAgent(TeacherAgent):
    """Diagnostic of information parity: the shipped teacher with its input cut to what the shipped student's
    raster shows (agent steps and lane points inside the raster's rectangle). If it drives as well as the
    teacher, the teacher knows little the student cannot see."""

    name = "teacher-raster-view"

    def __init__(self) -> None:
        super().__init__()
        self.raster = student_raster()

    def inside(self, xy: np.ndarray) -> np.ndarray:
        half_width = self.raster.size * self.raster.resolution / 2
        x, y = xy[..., 0], xy[..., 1]
        return (x < self.raster.metres_ahead) & (x > -self.raster.metres_behind) & (np.abs(y) < half_width)

    def cut(self, s: StructuredObservation) -> StructuredObservation:
        """The structured input less what lies outside the raster: agent steps (each past step is seen only
        where the raster shows it) and lane points."""
        agents = s.agents.copy()
        agents[..., 8] *= self.inside(agents[..., :2])
        agent_mask = s.agent_mask & (agents[:, -1, 8] > 0)
        lane_mask = s.lane_mask & self.inside(s.lanes[..., :2])
        return dataclasses.replace(s, agents=agents, agent_mask=agent_mask, lane_mask=lane_mask)

    def act(self, observation: AgentInput) -> Plan:
        return super().act(dataclasses.replace(observation, structured=self.cut(observation.structured)))


def weights_variant(base: type[A], class_name: str, name: str, doc: str, **attributes: str) -> type[A]:
    """The agent `name`, driving agents/weights/<name>.safetensors: a `base` that differs only by its weights
    (which a recipe in configs/ trains) and the given class attributes; class_name is its name in this module."""
    namespace = {"__module__": __name__, "__qualname__": class_name, "__doc__": doc}
    return type(class_name, (base,), namespace | {"name": name, "weights_file": f"{name}.safetensors"} | attributes)


TeacherBCAgent = weights_variant(
    TeacherAgent,
    "TeacherBCAgent",
    "teacher-bc",
    "The teacher before DAgger: behaviour cloning on the expert's own episodes; it drives the DAgger collection "
    "whose data the shipped teacher adds.",
)
TeacherNoRLAgent = weights_variant(
    TeacherAgent, "TeacherNoRLAgent", "teacher-no-rl", "Ablation: the teacher trained without RL status optimisation."
)
TeacherFocalAgent = weights_variant(
    TeacherAgent,
    "TeacherFocalAgent",
    "teacher-focal",
    "Ablation: hard-label focal classification instead of the KL soft labels.",
)
TeacherNoRecoveryAgent = weights_variant(
    TeacherAgent,
    "TeacherNoRecoveryAgent",
    "teacher-no-recovery",
    "Ablation: trained without the episodes that carry control noise.",
)


class StudentAgent(Agent):
    """The DistillDrive student: the BEV raster its weights were trained on, the command and its status in,
    the best mode of the command out. It sees nothing the simulator knows privately."""

    name = "student"
    inputs = frozenset({"bev", "status"})
    weights_file = "student.safetensors"
    recipe = "configs/student.yaml"  # what trains the weights file

    def __init__(self) -> None:
        import torch

        torch.set_num_threads(1)
        override = os.environ.get(STUDENT_WEIGHTS_VARIABLE) if self.weights_file == StudentAgent.weights_file else None
        path = Path(override or WEIGHTS / self.weights_file)
        if not path.exists():
            raise UserError(f"no student weights at {path}: train them with `simbench train student -c {self.recipe}`")
        self.model, metadata = load_model(path)
        if metadata.get("kind") != "student":
            raise UserError(f"{path}: not a student weights file (its metadata 'kind' is {metadata.get('kind')!r})")
        self.bev_config = BevConfig(**metadata["bev"])  # the runner renders the raster the weights were trained on

    def act(self, observation: AgentInput) -> Plan:
        import torch

        from agents.distilldrive.train import select_modes

        batch = {
            "bev": torch.from_numpy(np.ascontiguousarray(observation.bev))[None],
            "status": torch.from_numpy(np.asarray(observation.status, np.float32))[None],
        }
        with torch.no_grad():
            out = self.model(batch)
        modes = out["trajectories"][0].numpy().astype(float)
        scores = out["logits"][0].softmax(-1).numpy().astype(float)
        chosen = int(select_modes(out["logits"], torch.tensor([int(observation.command)]))[0])
        return Plan(modes[chosen], modes=modes, mode_scores=scores)


class StudentILAgent(StudentAgent):
    """The same network trained by imitation alone: perception losses, no distillation, no generative module,
    no RL (the paper's "none" row; configs/student-il.yaml)."""

    name = "student-il"
    weights_file = "student-il.safetensors"
    recipe = "configs/student-il.yaml"


def _ablation(row: str, what: str) -> type[StudentAgent]:
    """The student ablation trained by configs/ablations/<row>.yaml."""
    return weights_variant(
        StudentAgent,
        "StudentAblation" + "".join(part.capitalize() for part in row.split("-")) + "Agent",
        f"student-abl-{row}",
        f"Student ablation: {what}; trained offline on the shipped student's collected frames "
        f"(configs/ablations/{row}.yaml).",
        recipe=f"configs/ablations/{row}.yaml",
    )


# The paper's 2^3 table: knowledge distillation, the generative module, RL status optimisation, each on or off
StudentAblationNoneAgent = _ablation("none", "no KD, no generative module, no RL")
StudentAblationKdAgent = _ablation("kd", "KD only")
StudentAblationGenAgent = _ablation("gen", "the generative module only")
StudentAblationRlAgent = _ablation("rl", "RL only")
StudentAblationKdGenAgent = _ablation("kd-gen", "KD and the generative module, no RL")
StudentAblationKdRlAgent = _ablation("kd-rl", "KD and RL, no generative module")
StudentAblationGenRlAgent = _ablation("gen-rl", "the generative module and RL, no KD")
StudentAblationKdGenRlAgent = _ablation("kd-gen-rl", "KD, the generative module and RL (the full recipe)")
# The distillation terms alone (generative module and RL on)
StudentAblationKdEnAgent = _ablation("kd-en", "KD by L_en only")
StudentAblationKdDeAgent = _ablation("kd-de", "KD by L_de only")
StudentAblationKdClsAgent = _ablation("kd-cls", "KD by L_cls only")
# The distillation terms in pairs, and the full recipe with zeta 1.0 or a fixed matching instead of the Hungarian
StudentAblationKdEnDeAgent = _ablation("kd-en-de", "KD by L_en and L_de (no L_cls)")
StudentAblationKdEnClsAgent = _ablation("kd-en-cls", "KD by L_en and L_cls (no L_de)")
StudentAblationKdDeClsAgent = _ablation("kd-de-cls", "KD by L_de and L_cls (no L_en)")
StudentAblationZeta1Agent = _ablation("zeta1", "the full recipe, the generative module's training noise at zeta 1.0")
StudentAblationNoHungarianAgent = _ablation(
    "no-hungarian", "the full recipe, agent queries assigned to the nearest agents in order (no Hungarian matching)"
)


class EgoMLPAgent(Agent):
    """Ego status + command -> trajectory; sees nothing of the scene."""

    name = "ego-mlp"
    inputs = frozenset({"status"})

    def __init__(self) -> None:
        import torch

        torch.set_num_threads(1)
        self.model, _ = load_model(Path(os.environ.get("SIMBENCH_EGO_MLP_WEIGHTS", WEIGHTS / "ego-mlp.safetensors")))

    def act(self, observation: AgentInput) -> Plan:
        import torch

        from agents.distilldrive.model import STATUS_SCALE

        with torch.no_grad():
            status = torch.from_numpy(np.asarray(observation.status, np.float32))[None] / STATUS_SCALE
            plan = self.model(status, torch.tensor([int(observation.command)]))[0]
        return Plan(plan.numpy().astype(float))
