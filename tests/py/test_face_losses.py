"""The face CNN's training extras: class-balanced and mixed losses, the ensemble teacher, and
checkpoints that resume a run to the bit."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
import torch
import torch.nn.functional as F
from test_face_train import write_folder

from emonav.face.classes import FOUR_CLASSES
from emonav.face.dataset import load_image_folder
from emonav.face.losses import class_weights, label_loss, mix_batch, smoothed_cross_entropy
from emonav.face.teacher import teacher_logits
from emonav.face.train import TrainConfig, train_arrays, training_loss
from emonav.face.weights import load_weights


def test_smoothed_cross_entropy_is_pytorchs_and_weighs_by_the_true_class() -> None:
    logits = torch.tensor([[2.0, 0.5, -1.0, 0.0], [0.1, 0.2, 0.3, 0.4], [1.0, 1.0, 1.0, 1.0]])
    labels = torch.tensor([0, 3, 2])
    ce = smoothed_cross_entropy(logits, labels, 0.1)
    assert torch.allclose(ce.mean(), F.cross_entropy(logits, labels, label_smoothing=0.1))
    # by hand, sample 0: −(0.9 · log p_0 + 0.1 · mean_k log p_k)
    logp = torch.log_softmax(logits[0], dim=0)
    assert float(ce[0]) == pytest.approx(float(-(0.9 * logp[0] + 0.1 * logp.mean())), rel=1e-6)
    assert float(ce[2]) == pytest.approx(math.log(4), rel=1e-6)  # uniform: log K at any ε
    w = torch.tensor([1.0, 2.0, 3.0, 4.0])
    assert torch.allclose(smoothed_cross_entropy(logits, labels, 0.1, w), ce * w[labels])
    with pytest.raises(ValueError, match="at least 2 classes"):
        smoothed_cross_entropy(logits[:, :1], labels * 0, 0.1)


def test_class_weights_give_every_class_the_same_total() -> None:
    labels = np.array([0, 1, 1, 1, 2, 2])
    w = class_weights(labels, 3)
    assert torch.allclose(w, torch.tensor([2.0, 2 / 3, 1.0]))  # N / (K · n_c) = 6 / (3 · n_c)
    assert float(w[torch.from_numpy(labels)].mean()) == pytest.approx(1.0)
    with pytest.raises(ValueError, match=r"every class present, got counts \[2 0 1\]"):
        class_weights(np.array([0, 0, 2]), 3)


def test_mixup_blends_and_cutmix_pastes_the_shuffled_batch() -> None:
    x = torch.arange(2 * 1 * 8 * 8, dtype=torch.float32).reshape(2, 1, 8, 8)
    same, none = mix_batch(x, 0.0, 0.0, np.random.default_rng(0), torch.Generator())
    assert same is x and none is None
    mixed, mix = mix_batch(x, 0.4, 0.0, np.random.default_rng(0), torch.Generator().manual_seed(1))
    assert mix is not None and mix.kind == "mixup" and 0 < mix.lam < 1
    assert torch.allclose(mixed, mix.lam * x + (1 - mix.lam) * x[mix.perm])
    for seed in range(6):
        cut, m = mix_batch(x, 0.0, 1.0, np.random.default_rng(seed), torch.Generator())
        assert m is not None and m.kind == "cutmix"
        from_other = cut != x  # with distinct pixel values, a pasted pixel differs
        own = cut == x
        assert torch.equal(cut[from_other], x[m.perm][from_other])
        if not torch.equal(m.perm, torch.arange(2)):  # λ is the exact uncovered share
            assert float(own[0].float().mean()) == pytest.approx(m.lam)
    with pytest.raises(ValueError, match="finite and ≥ 0"):
        mix_batch(x, -1.0, 0.0, np.random.default_rng(0), torch.Generator())


def test_the_mixed_loss_is_the_blend_of_both_labels_losses() -> None:
    logits = torch.tensor([[2.0, 0.5, -1.0, 0.0], [0.1, 0.2, 0.3, 0.4]])
    labels = torch.tensor([0, 3])
    _, mix = mix_batch(
        torch.zeros(2, 1, 4, 4), 1.0, 0.0, np.random.default_rng(3), torch.Generator()
    )
    assert mix is not None
    a = smoothed_cross_entropy(logits, labels, 0.1)
    b = smoothed_cross_entropy(logits, labels[mix.perm], 0.1)
    want = (mix.lam * a + (1 - mix.lam) * b).mean()
    assert torch.allclose(label_loss(logits, labels, 0.1, None, mix), want)
    cfg = TrainConfig(distill_weight=0.5)
    assert torch.allclose(training_loss(logits, labels, cfg, logits, mix=mix), 0.5 * want)
    with pytest.raises(ValueError, match=r"TrainConfig\.mixup"):
        TrainConfig(mixup=-0.1)


def test_an_ensemble_teacher_averages_its_members_log_probabilities() -> None:
    x = torch.rand(3, 1, 64, 64) * 2 - 1
    one = teacher_logits("emonav", FOUR_CLASSES)(x)
    two = teacher_logits("emonav+emonav", FOUR_CLASSES)(x)
    assert torch.allclose(two, torch.log_softmax(one, dim=1), atol=1e-6)
    with pytest.raises(ValueError, match="an empty name between"):
        teacher_logits("emonav+", FOUR_CLASSES)


class _Killed(Exception):
    pass


def test_a_killed_run_resumes_to_the_same_weights(tmp_path: Path) -> None:
    tr = load_image_folder(write_folder(tmp_path / "train", 5, FOUR_CLASSES, seed=2), FOUR_CLASSES)
    va = load_image_folder(write_folder(tmp_path / "val", 2, FOUR_CLASSES, seed=3), FOUR_CLASSES)
    cfg = TrainConfig(epochs=3, batch_size=8, seed=1, threads=1, mixup=0.2, cutmix=1.0)
    cfg = TrainConfig(**{**cfg.__dict__, "class_balanced": True})
    whole = train_arrays(tr, va, config=cfg, progress=False, max_steps=2)
    ckpt = tmp_path / "run.ckpt"

    def die_after_epoch_2(msg: str) -> None:
        if msg.startswith("epoch  2"):
            raise _Killed

    with pytest.raises(_Killed):
        train_arrays(
            tr, va, config=cfg, progress=False, max_steps=2, checkpoint=ckpt,
            log=die_after_epoch_2,
        )  # fmt: skip
    assert ckpt.is_file()  # epoch 1's state; epoch 2 died before its checkpoint
    resumed_cfg = TrainConfig(**{**cfg.__dict__, "max_minutes": 5.0})  # a new budget is allowed
    got = train_arrays(
        tr, va, config=resumed_cfg, progress=False, max_steps=2, checkpoint=ckpt, resume=True
    )
    assert got.epochs_run == whole.epochs_run == 3 and got.best_epoch == whole.best_epoch

    def timeless(history: list[dict[str, float]]) -> list[dict[str, float]]:
        return [{k: v for k, v in h.items() if k != "seconds"} for h in history]

    assert timeless(got.history) == timeless(whole.history)
    a, b = whole.model.state_dict(), got.model.state_dict()
    assert all(torch.equal(a[k], b[k]) for k in a)
    other = TrainConfig(**{**cfg.__dict__, "learning_rate": 1e-3})
    with pytest.raises(ValueError, match=r"other settings \(learning_rate: checkpoint 0\.003"):
        train_arrays(tr, va, config=other, progress=False, checkpoint=ckpt, resume=True)
    with pytest.raises(FileNotFoundError, match="no checkpoint to resume from"):
        train_arrays(tr, va, config=cfg, progress=False, checkpoint=tmp_path / "x", resume=True)
    (tmp_path / "junk.ckpt").write_bytes(b"not a checkpoint")
    with pytest.raises(ValueError, match="not a readable training checkpoint"):
        train_arrays(tr, va, config=cfg, progress=False, checkpoint=tmp_path / "junk.ckpt",
                     resume=True)  # fmt: skip
    with pytest.raises(ValueError, match="resume needs the checkpoint"):
        train_arrays(tr, va, config=cfg, progress=False, resume=True)


def test_train_cli_checkpoints_and_resumes(
    tmp_path: Path, run_face_cli: Callable[[list[str]], int], capsys: pytest.CaptureFixture[str]
) -> None:
    tr = write_folder(tmp_path / "train", 3, FOUR_CLASSES, seed=2)
    va = write_folder(tmp_path / "val", 2, FOUR_CLASSES, seed=3)
    base = ["face", "train", "--train", str(tr), "--val", str(va), "--out", str(tmp_path / "w.npz")]
    base += ["--epochs", "1", "--batch-size", "8", "--no-progress", "--mixup", "0.2"]
    assert run_face_cli([*base, "--resume"]) == 2
    assert "resume needs the checkpoint" in capsys.readouterr().err
    ckpt = tmp_path / "c.ckpt"
    assert run_face_cli([*base, "--checkpoint", str(ckpt), "--class-balanced"]) == 0
    meta = load_weights(tmp_path / "w.npz").meta
    assert meta["config"]["mixup"] == 0.2 and meta["config"]["class_balanced"] is True
    assert "--checkpoint" in meta["command"] and ckpt.is_file()
    assert run_face_cli([*base, "--checkpoint", str(ckpt), "--resume"]) == 2  # not balanced now
    assert "class_balanced: checkpoint True, now False" in capsys.readouterr().err
