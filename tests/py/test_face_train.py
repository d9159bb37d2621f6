"""The facial-emotion channel's data, training and evaluation: image folders, augmentation,
training runs (with and without a teacher), the distillation loss and `emonav face eval`.
Everything here runs offline with the shipped weights."""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from pathlib import Path

import cv2
import numpy as np
import pytest
import torch

from emonav import face
from emonav.face.classes import FOUR_CLASSES
from emonav.face.dataset import load_image_folder
from emonav.face.evaluate import evaluate
from emonav.face.train import TrainConfig, augment, train, train_arrays, training_loss
from emonav.face.weights import load_weights

ROOT = Path(__file__).resolve().parents[2]
DATA = Path(os.environ.get("EMONAV_DATA", ROOT.parent / "shared" / "data"))
pytestmark = pytest.mark.usefixtures("torch_one_thread")


def write_folder(root: Path, per_class: int, classes: tuple[str, ...], seed: int) -> Path:
    """A tiny FER-style folder: per class, 48×48 images with a class-dependent pattern."""
    rng = np.random.default_rng(seed)
    for k, name in enumerate(classes):
        (root / name).mkdir(parents=True)
        for i in range(per_class):
            img = rng.integers(0, 60, (48, 48)).astype(np.uint8) + np.uint8(40 * k)
            cv2.imwrite(str(root / name / f"{i}.png"), img)
    return root


def test_image_folder_loading(tmp_path: Path) -> None:
    root = write_folder(tmp_path / "d", 3, (*FOUR_CLASSES, "fear"), seed=1)
    data = load_image_folder(root, FOUR_CLASSES)
    assert (
        data.images.shape == (12, 64, 64)
        and data.labels.tolist() == [0] * 3 + [1] * 3 + [2] * 3 + [3] * 3
    )
    assert data.skipped == {"fear": 3}
    assert len(load_image_folder(root, FOUR_CLASSES, limit_per_class=2)) == 8
    with pytest.raises(FileNotFoundError, match="no sub-folder for class 'surprise'"):
        load_image_folder(root, ("surprise",))
    (root / "angry" / "broken.jpg").write_text("x")
    with pytest.raises(ValueError, match=r"broken\.jpg is not an image"):
        load_image_folder(root, FOUR_CLASSES)


def test_augmentation_is_seeded_and_stays_in_range() -> None:
    x = torch.from_numpy(
        face.preprocess(np.random.default_rng(0).integers(0, 256, (6, 48, 48), np.uint8))
    )
    a = augment(x, torch.Generator().manual_seed(4))
    b = augment(x, torch.Generator().manual_seed(4))
    assert torch.equal(a, b) and a.shape == x.shape
    assert float(a.min()) >= -1.0 and float(a.max()) <= 1.0 and not torch.equal(a, x)


def test_train_smoke_run_writes_loadable_weights(tmp_path: Path) -> None:
    tr = write_folder(tmp_path / "train", 6, FOUR_CLASSES, seed=2)
    va = write_folder(tmp_path / "val", 2, FOUR_CLASSES, seed=3)
    cfg = TrainConfig(epochs=2, batch_size=8, seed=1)
    result = train(tr, va, tmp_path / "w.npz", config=cfg, progress=False, max_steps=2)
    assert result.epochs_run == 2 and len(result.history) == 2
    loaded = load_weights(tmp_path / "w.npz")
    assert loaded.classes == FOUR_CLASSES
    assert loaded.meta["config"]["seed"] == 1 and loaded.meta["best_epoch"] in (1, 2)
    again = train(tr, va, tmp_path / "w2.npz", config=cfg, progress=False, max_steps=2)

    def timeless(history: list[dict[str, float]]) -> list[dict[str, float]]:
        return [{k: v for k, v in h.items() if k != "seconds"} for h in history]

    assert timeless(again.history) == timeless(result.history)  # same seed, same run
    with pytest.raises(ValueError, match=r"TrainConfig\.epochs"):
        TrainConfig(epochs=0)


def test_distillation_loss_numerics_and_teacher_checks(tmp_path: Path) -> None:
    logits = torch.tensor([[2.0, 0.5, -1.0, 0.0], [0.1, 0.2, 0.3, 0.4]], requires_grad=True)
    labels = torch.tensor([0, 3])
    teacher = torch.tensor([[0.0, 3.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]])
    plain = TrainConfig(label_smoothing=0.0)
    ce = torch.nn.functional.cross_entropy(logits, labels)
    assert torch.allclose(training_loss(logits, labels, plain), ce)
    cfg = TrainConfig(label_smoothing=0.0, distill_weight=0.25, distill_temperature=2.0)
    p_t = torch.softmax(teacher / 2, dim=1)
    kl = (p_t * (torch.log(p_t) - torch.log_softmax(logits / 2, dim=1))).sum(1).mean()
    assert torch.allclose(training_loss(logits, labels, cfg, teacher), 0.75 * ce + 0.25 * 4 * kl)
    only = TrainConfig(distill_weight=1.0)  # the soft term alone vanishes at the teacher
    assert float(training_loss(teacher, labels, only, teacher)) == pytest.approx(0.0, abs=1e-6)
    grad = torch.autograd.grad(training_loss(logits, labels, only, teacher), logits)[0]
    assert grad[0, 1] < 0 < grad[0, 0]  # descending raises the teacher's class, lowers the other
    with pytest.raises(ValueError, match=r"TrainConfig\.distill_weight"):
        TrainConfig(teacher="emonav", distill_weight=1.5)
    with pytest.raises(ValueError, match=r"TrainConfig\.distill_temperature"):
        TrainConfig(teacher="emonav", distill_temperature=0.0)
    other = load_image_folder(
        write_folder(tmp_path / "f", 2, ("fear", "happy"), 4), ("fear", "happy")
    )
    with pytest.raises(ValueError, match=r"teacher weights emonav have no output for \['fear'\]"):
        train_arrays(other, other, config=TrainConfig(classes=("fear", "happy"), teacher="emonav"))


def test_train_with_a_teacher_runs_and_records_it(tmp_path: Path) -> None:
    tr = write_folder(tmp_path / "train", 4, FOUR_CLASSES, seed=2)
    va = write_folder(tmp_path / "val", 2, FOUR_CLASSES, seed=3)
    cfg = TrainConfig(epochs=1, batch_size=8, seed=1, teacher="emonav")
    result = train(tr, va, tmp_path / "w.npz", config=cfg, progress=False, max_steps=2)
    assert result.epochs_run == 1
    assert load_weights(tmp_path / "w.npz").meta["config"]["teacher"] == "emonav"


def test_eval_cli_writes_json_and_confusion_png(
    tmp_path: Path, run_face_cli: Callable[[list[str]], int]
) -> None:
    root = write_folder(tmp_path / "val", 3, (*FOUR_CLASSES, "disgust"), seed=4)
    js, plots = tmp_path / "eval.json", tmp_path / "plots"
    assert (
        run_face_cli(
            ["face", "eval", "--data", str(root), "--json", str(js), "--plots", str(plots)]
        )
        == 0
    )
    rec = json.loads(js.read_text())
    assert rec["n"] == 12 and set(rec["recall"]) == set(FOUR_CLASSES)
    assert np.array(rec["confusion"]).sum() == 12 and 0 <= rec["accuracy_4class"] <= 1
    assert rec["skipped"] == {"disgust": 3} and "accuracy_7class" not in rec
    assert (plots / "confusion_4class.png").read_bytes()[:4] == b"\x89PNG"
    assert run_face_cli(["face", "eval", "--data", str(tmp_path / "missing")]) == 2


@pytest.mark.skipif(not (DATA / "fer2013" / "val").is_dir(), reason=f"no FER-2013 at {DATA}")
def test_shipped_weights_on_a_fer_val_subset(shipped: face.FaceClassifier) -> None:
    result = evaluate(shipped, DATA / "fer2013" / "val", limit_per_class=100)
    assert result.n == 400
    assert result.accuracy_4class > 0.64  # the full val figure is in MODEL_CARD.md
    assert result.recall["happy"] > 0.8


def test_face_eval_skips_and_reports_an_unreadable_image(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    root = write_folder(tmp_path / "val", 3, FOUR_CLASSES, seed=6)
    (root / "sad" / "broken.png").write_bytes(b"\x89PNG\r\n\x1a\n truncated")
    js = tmp_path / "eval.json"
    from emonav.cli import main  # through emonav's own entry point

    code = main(["face", "eval", "--data", str(root), "--json", str(js)])
    err = capsys.readouterr().err
    assert code == 0
    rec = json.loads(js.read_text())
    assert rec["n"] == 12  # the three readable images of each class
    assert [u["path"] for u in rec["unreadable"]] == [str(root / "sad" / "broken.png")]
    assert "left out, unreadable: 1 file(s)" in err and "broken.png" in err
    with pytest.raises(ValueError, match=r"broken\.png is not an image"):
        load_image_folder(root, FOUR_CLASSES)
