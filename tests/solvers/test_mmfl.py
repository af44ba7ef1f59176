"""MMFL: image builder, decoder validity, training signal, checkpoints, solvers (CPU, seeded)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

torch = pytest.importorskip("torch")

from gtspbench.instance import Instance  # noqa: E402
from gtspbench.instances.families import FAMILIES, generate  # noqa: E402
from gtspbench.solver_api import Budget, Status  # noqa: E402
from solvers.mmfl import MMFLNoFusionSolver, MMFLSolver, POMOSolver  # noqa: E402
from solvers.mmfl.checkpoints import COMMITTED_DIR, committed_models, load_resume, load_weights, save_weights  # noqa: E402
from solvers.mmfl.image import ars_side, build_images  # noqa: E402
from solvers.mmfl.model import VARIANTS, MMFLModel, ModelConfig  # noqa: E402
from solvers.mmfl.problem import dihedral, instances_batch, model_coords, random_scale_batch  # noqa: E402
from solvers.mmfl.rollout import construct  # noqa: E402
from solvers.mmfl.train import main as train_main  # noqa: E402
from solvers.mmfl.train import reinforce_loss  # noqa: E402

torch.set_num_threads(1)


def _model(variant: str, seed: int = 0) -> MMFLModel:
    torch.manual_seed(seed)
    return MMFLModel(ModelConfig(variant=variant)).eval()


def _no_depot(inst: Instance, scale: float = 37.0) -> Instance:
    """The instance without its depot, coordinates moved out of the unit square (GTSPLIB-like)."""
    return Instance(
        f"{inst.name}-nodepot",
        inst.cluster_of[1:] - 1,
        inst.costs[1:, 1:] * scale,
        coords=inst.coords[1:] * scale + 5.0,
    )


# --- image builder -------------------------------------------------------------------------


@pytest.mark.parametrize("points, side", [(20, 48), (21, 48), (100, 112), (101, 112), (200, 144), (201, 144), (1, 16)])
def test_ars_side(points, side):
    assert ars_side(points) == side == math.ceil(10 * math.sqrt(points) / 16) * 16


def test_image_puts_each_label_at_its_pixel():
    rng = np.random.default_rng(3)
    xy = rng.random((21, 2))
    labels = np.concatenate([[0], rng.integers(1, 5, 20)])
    img, sides = build_images(
        torch.tensor(xy[None], dtype=torch.float32), torch.tensor(labels[None]), torch.ones(1, 21, dtype=torch.bool)
    )
    W = 48
    assert img.shape == (1, 1, W, W) and int(sides[0]) == W
    expect = np.zeros((W, W))
    for (x, y), c in zip(xy.astype(np.float32), labels):
        r, col = int(np.floor(y * (W - 1))), int(np.floor(x * (W - 1)))
        expect[r, col] = max(expect[r, col], c + 1)  # a shared pixel keeps the larger value
    np.testing.assert_array_equal(img[0, 0].numpy(), expect)


def test_image_padding_and_mixed_sizes():
    small, big = generate("n20-m4", 0), generate("n100-m20", 0)
    b = instances_batch([small, big])
    img, sides = build_images(b.coords, b.labels, b.node_mask)
    assert sides.tolist() == [48, 112] and img.shape[-1] == 112
    alone, _ = build_images(b.coords[:1, :21], b.labels[:1, :21], b.node_mask[:1, :21])
    # the small instance's image is its own image, zero padded; padding nodes draw nothing
    np.testing.assert_array_equal(img[0, 0, :48, :48].numpy(), alone[0, 0].numpy())
    assert float(img[0, 0, 48:].abs().sum() + img[0, 0, :, 48:].abs().sum()) == 0.0
    assert int((img[1] > 0).sum()) <= 101 and float(img[1].max()) == big.m


# --- decoder -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "variant, families", [("mmfl", FAMILIES), ("mmfl-nofusion", ("n20-m4", "mixed")), ("pomo", ("n50-m10", "small"))]
)
def test_decoder_tours_are_valid_on_every_family(variant, families):
    """The decoder's masking does not depend on the encoder: every family with MMFL, a
    mixed-size batch with each ablation; random weights, greedy and sampling."""
    insts = [generate(f, 1) for f in families] + [_no_depot(generate("n50-m10", 2))]
    batch = instances_batch(insts)
    model = _model(variant)
    with torch.no_grad():
        outs = [
            construct(model, batch, sample=False),
            construct(model, batch, sample=True, generator=torch.Generator().manual_seed(0)),
        ]
    for out in outs:
        for b, inst in enumerate(insts):
            for p in np.flatnonzero(batch.rollout_mask[b].numpy()):
                tour = out.nodes[b, p, : inst.m].numpy()
                inst.validate(tour)
                assert np.all(out.nodes[b, p, inst.m :].numpy() == tour[-1])  # padding repeats
                if inst.depot is not None:  # family coordinates are the model's coordinates
                    assert out.lengths[b, p].item() == pytest.approx(inst.tour_cost(tour), rel=1e-4)


@settings(deadline=None, max_examples=25, derandomize=True)
@given(n=st.integers(2, 30), m=st.integers(1, 12), depot=st.booleans(), seed=st.integers(0, 10**6))
def test_decoder_tours_are_valid_on_random_structures(n, m, depot, seed):
    """Singleton clusters, one cluster, clusters of every size, with or without a depot."""
    m = min(m, n)
    rng = np.random.default_rng(seed)
    labels = rng.permutation(np.concatenate([np.arange(m), rng.integers(0, m, n - m)]))
    xy = rng.random((n + depot, 2)) * (1.0 if depot else 50.0)
    cluster_of = np.concatenate([[0], labels + 1]) if depot else labels
    d = np.linalg.norm(xy[:, None] - xy[None], axis=-1)
    inst = Instance("rand", cluster_of, d, coords=xy, depot=0 if depot else None)
    batch = instances_batch([inst, generate("n20-m4", 0)])
    with torch.no_grad():
        out = construct(_model("pomo"), batch, sample=True, generator=torch.Generator().manual_seed(seed))
    for p in np.flatnonzero(batch.rollout_mask[0].numpy()):
        inst.validate(out.nodes[0, p, : inst.m].numpy())


def test_multistart_prefix_is_depot_then_its_nearest_neighbours():
    inst = generate("n50-m10", 4)
    b = instances_batch([inst])
    k = 50 // 4
    assert b.prefix.shape == (1, k, 2) and bool(b.rollout_mask.all())
    assert b.prefix[0, :, 0].tolist() == [0] * k
    nearest = np.argsort(inst.costs[0, 1:])[:k] + 1
    assert sorted(b.prefix[0, :, 1].tolist()) == sorted(nearest.tolist())


def test_no_depot_instance_normalised_and_started_from_smallest_cluster():
    inst = _no_depot(generate("mixed", 3))
    xy = model_coords(inst)
    assert xy.min() == pytest.approx(0.0) and xy.max() == pytest.approx(1.0)
    ratio = (xy[1] - xy[0]) / (inst.coords[1] - inst.coords[0])
    assert ratio[0] == pytest.approx(ratio[1])  # isotropic
    b = instances_batch([inst])
    c = int(np.argmin(inst.cluster_sizes))
    smallest = inst.clusters[c]
    k = inst.n // 4
    assert b.prefix.shape[1] == len(smallest) * k and int(b.prefix_len[0]) == 2
    assert set(b.prefix[0, :, 0].tolist()) == set(smallest.tolist())
    for s, v in b.prefix[0].tolist():  # then the k nearest vertices of the other clusters
        others = np.flatnonzero(inst.cluster_of != c)
        assert v in others[np.argsort(inst.costs[s, others])[:k]]


def test_dihedral_preserves_distances():
    xy = torch.rand(1, 30, 2, generator=torch.Generator().manual_seed(1), dtype=torch.float64)
    d0 = torch.cdist(xy, xy)
    for a in range(8):
        torch.testing.assert_close(torch.cdist(dihedral(xy, a), dihedral(xy, a)), d0)
    assert len({tuple(dihedral(xy, a)[0, 0].tolist()) for a in range(8)}) == 8


# --- training --------------------------------------------------------------------------


def test_reinforce_loss_pushes_towards_shorter_tours():
    lengths = torch.tensor([[1.0, 3.0]])
    logp = torch.zeros(1, 2, requires_grad=True)
    reinforce_loss(lengths, logp).backward()
    assert logp.grad[0, 0] < 0 < logp.grad[0, 1]  # descent raises the shorter tour's probability


def test_training_steps_shorten_greedy_tours_on_a_fixed_batch():
    """Tour length, not the loss (the REINFORCE loss is not a quality measure): 40 steps on one
    fixed batch of n=12 instances shorten its mean greedy best-of-k tour by over 10%."""
    from solvers.mmfl.train import train_step

    torch.manual_seed(0)
    model = MMFLModel(ModelConfig(variant="pomo"))
    batch = random_scale_batch(16, 12, 4, torch.Generator().manual_seed(5))
    opt = torch.optim.Adam(model.parameters(), lr=5e-4)
    gen = torch.Generator().manual_seed(0)

    def greedy() -> float:
        with torch.no_grad():
            return float(construct(model.eval(), batch, sample=False).lengths.min(1).values.mean())

    before = greedy()
    model.train()
    for _ in range(40):
        train_step(model, opt, batch, gen, clip=1.0)
    assert greedy() < 0.9 * before


def _train(tmp_path, *extra) -> None:
    args = [
        "--variant",
        "pomo",
        "--size",
        "n12-m3",
        "--epochs",
        "2",
        "--epoch-size",
        "16",
        "--batch-size",
        "8",
        "--val-size",
        "8",
        "--no-progress",
        "--run-dir",
        str(tmp_path),
    ]
    assert train_main(args + list(extra)) == 0


def test_training_is_deterministic_and_resumes_exactly(tmp_path):
    _train(tmp_path / "straight", "--max-batches", "4")
    _train(tmp_path / "stopped", "--max-batches", "2")
    _train(tmp_path / "stopped", "--max-batches", "4")
    a = load_resume(tmp_path / "straight" / "resume.pt")
    b = load_resume(tmp_path / "stopped" / "resume.pt")
    assert a["step"] == b["step"] == 4 and a["instances_seen"] == 32
    for k in a["model"]:
        torch.testing.assert_close(a["model"][k], b["model"][k], rtol=0, atol=0)
    log = (tmp_path / "stopped" / "log.csv").read_text().splitlines()
    assert log[0].startswith("epoch,batch,instances_seen") and len(log) == 4  # start, 1, 2 (0.25 x2 logs)


# --- checkpoints -----------------------------------------------------------------------


@pytest.mark.parametrize("variant", VARIANTS)
def test_weights_saved_and_loaded_give_identical_outputs(tmp_path, variant):
    model = _model(variant, seed=1)
    with torch.no_grad():  # round to float16 first: the committed format
        for p in model.parameters():
            p.copy_(p.half().float())
    save_weights(model, tmp_path / "w.pt")
    loaded = load_weights(tmp_path / "w.pt")
    batch = instances_batch([generate("n50-m10", 0), generate("small", 0)])
    with torch.no_grad():
        x, y = construct(model, batch, sample=False), construct(loaded, batch, sample=False)
    assert torch.equal(x.nodes, y.nodes) and torch.equal(x.lengths, y.lengths)


def test_export_writes_card_and_solver_uses_it(tmp_path):
    _train(tmp_path / "run", "--max-batches", "2")
    assert (
        train_main(
            [
                "--variant",
                "pomo",
                "--size",
                "n12-m3",
                "--run-dir",
                str(tmp_path / "run"),
                "--export",
                "--export-dir",
                str(tmp_path / "ck"),
            ]
        )
        == 0
    )
    card = (tmp_path / "ck" / "pomo-n12-m3.json").read_text()
    for key in ("instances_seen", "epochs_completed", "wall_time_s", "hardware", "mean_tour_length"):
        assert key in card
    solver = POMOSolver(checkpoints=str(tmp_path / "ck"))
    inst = generate("n20-m4", 7)
    sol = solver.solve(inst, Budget(), seed=0)
    assert sol.status is Status.OK and sol.metadata["model"] == "pomo-n12-m3"
    # a warm start begins from exactly those weights and says so in its card
    warm = ["--variant", "pomo", "--size", "n16-m4", "--run-dir", str(tmp_path / "warm")]
    assert (
        train_main(
            warm
            + [
                "--epochs",
                "1",
                "--epoch-size",
                "8",
                "--batch-size",
                "8",
                "--val-size",
                "8",
                "--no-progress",
                "--max-batches",
                "1",
                "--init-from",
                str(tmp_path / "ck" / "pomo-n12-m3.pt"),
            ]
        )
        == 0
    )
    assert train_main(warm + ["--export", "--export-dir", str(tmp_path / "ck")]) == 0
    info = json.loads((tmp_path / "ck" / "pomo-n16-m4.json").read_text())
    assert info["init_from"]["weights"] == "pomo-n12-m3.pt" and info["init_from"]["n"] == 12


# --- solvers ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def random_checkpoints(tmp_path_factory):
    """Random-weight models of every variant at n20-m4 and n100-m20, with minimal cards."""
    from solvers.mmfl.checkpoints import write_card

    directory = tmp_path_factory.mktemp("ck")
    for variant in VARIANTS:
        for n, m in ((20, 4), (100, 20)):
            save_weights(_model(variant, seed=n), directory / f"{variant}-n{n}-m{m}.pt")
            write_card(
                directory / f"{variant}-n{n}-m{m}.json", {"variant": variant, "n": n, "m": m, "instances_seen": 0}
            )
    return str(directory)


@pytest.mark.parametrize("cls", [MMFLSolver, MMFLNoFusionSolver, POMOSolver])
def test_solver_loads_committed_checkpoint_and_solves(cls):
    found = committed_models(cls.variant)
    assert {(20, 4), (50, 10), (100, 20), (150, 30), (200, 40)} <= set(found), (
        f"committed checkpoints in {COMMITTED_DIR}"
    )
    solver = cls(augment=1)
    solver.warm_up()
    inst = generate("random", 0)  # 100 points and a depot: nearest to the n100-m20 model
    sol = solver.solve(inst, Budget(), seed=0)
    assert sol.status is Status.OK, sol.message
    inst.validate(sol.tour)
    assert sol.metadata["model"] == f"{cls.variant}-n100-m20"  # nearest trained size


def test_augmentation_never_worse_and_sampling_is_seeded(random_checkpoints):
    plain = POMOSolver(augment=1, checkpoints=random_checkpoints)
    aug = POMOSolver(augment=8, checkpoints=random_checkpoints)
    insts = [generate("n50-m10", i) for i in range(3)] + [_no_depot(generate("large", 0))]
    for inst in insts:
        c1 = plain.solve(inst, Budget()).cost
        c8 = aug.solve(inst, Budget()).cost
        assert c8 <= c1 + 1e-9
    s = POMOSolver(mode="sample", augment=1, checkpoints=random_checkpoints)
    a, b = s.solve(insts[0], Budget(work_limit=4), seed=3), s.solve(insts[0], Budget(work_limit=4), seed=3)
    assert a.tour == b.tour and a.metadata["rollouts"] == 4 * (50 // 4)


def test_solve_many_matches_one_by_one_and_marks_unsupported(random_checkpoints):
    solver = MMFLSolver(augment=1, checkpoints=random_checkpoints)
    insts = [
        generate("n20-m4", 0),
        generate("n100-m20", 1),
        generate("n50-m10", 2),
        Instance("matrix", generate("n20-m4", 0).cluster_of, generate("n20-m4", 0).costs),
    ]
    many = solver.solve_many(insts)
    assert many[3].status is Status.UNSUPPORTED
    for inst, sol in zip(insts[:3], many[:3]):
        one = solver.solve(inst, Budget())
        assert sol.status is Status.OK and sol.cost == pytest.approx(one.cost, rel=1e-9)


def test_the_studys_decode_settings_are_distinct_points(random_checkpoints):
    """time-to-quality's neural settings: each a point (rollouts, time, cost) of its own."""
    from gtspbench.run.config import build_config, embedded_config, load_yaml

    data = load_yaml(embedded_config("time-to-quality"))
    data["families"], data["instances"] = ["n20-m4"], "0"
    specs = [s for s in build_config(data).sweep.solvers if s.name == "mmfl"]
    assert len(specs) == 5 and len({s.label for s in specs}) == 5
    inst = generate("n20-m4", 0)
    sols = [MMFLSolver(**dict(s.options), checkpoints=random_checkpoints).solve(inst, Budget(), 0) for s in specs]
    rollouts = [s.metadata["rollouts"] for s in sols]
    assert rollouts == sorted(rollouts) and len(set(rollouts)) == 5
    assert sols[1].cost <= sols[0].cost + 1e-9  # x8 includes the identity image
    assert all(s.wall_s > 0 for s in sols)


# --- faster code, same computation (issue 18) ----------------------------------------------


def test_batched_ars_sides_equal_the_formula():
    from solvers.mmfl.image import ars_sides

    counts = torch.arange(1, 600)
    assert ars_sides(counts).tolist() == [ars_side(int(k)) for k in counts]


@pytest.mark.parametrize("variant", VARIANTS)
def test_unpadded_fast_path_gives_the_padded_path_result(variant):
    """A batch without padding skips the attention masks (None); the same batch with one
    padded instance beside it goes the masked way: the unpadded rows agree within float
    tolerance and choose the same tours."""
    model = _model(variant, seed=2)
    same = instances_batch([generate("n20-m4", i) for i in range(3)])
    mixed = instances_batch([generate("n20-m4", i) for i in range(3)] + [generate("n50-m10", 0)])
    with torch.no_grad():
        a = model.encode(same.coords, same.labels, same.node_mask)
        b = model.encode(mixed.coords, mixed.labels, mixed.node_mask)
        ra, rb = construct(model, same, sample=False), construct(model, mixed, sample=False)
    for key in ("ql", "ks", "qg"):
        torch.testing.assert_close(a[key], b[key][:3, : a[key].shape[1]], rtol=1e-4, atol=1e-5)
    P, T = ra.nodes.shape[1:]
    assert torch.equal(ra.nodes, rb.nodes[:3, :P, :T])


def test_decoder_query_precomputed_per_node_equals_projection_per_step():
    """W_last h_last, gathered from the per-node projection, is the projection of h_last."""
    model = _model("pomo", seed=3)
    batch = instances_batch([generate("n50-m10", 1)])
    with torch.no_grad():
        h = model.graph(batch.coords, batch.labels, batch.node_mask)
        cache = model.encode(batch.coords, batch.labels, batch.node_mask)
        last = batch.prefix[:, :, 1]
        gathered = torch.gather(cache["ql"], 1, last.unsqueeze(-1).expand(-1, -1, h.shape[-1]))
        direct = model.decoder.q_last(torch.gather(h, 1, last.unsqueeze(-1).expand(-1, -1, h.shape[-1])))
    torch.testing.assert_close(gathered, direct, rtol=1e-5, atol=1e-6)


def test_bf16_autocast_path_trains_on_cpu(tmp_path):
    """The CUDA mixed-precision path (bf16 autocast) through the same code on the CPU."""
    _train(tmp_path / "bf16", "--max-batches", "2", "--precision", "bf16")
    rows = (tmp_path / "bf16" / "log.csv").read_text().splitlines()[1:]
    assert len(rows) == 2 and all(math.isfinite(float(r.split(",")[5])) for r in rows)
    assert sorted(p.name for p in (tmp_path / "bf16" / "snapshots").iterdir()) == ["i0.pt", "i16.pt"]


@pytest.mark.skipif(torch.cuda.is_available(), reason="tests the message without CUDA")
def test_cuda_without_cuda_is_one_clear_line(tmp_path, capsys):
    assert train_main(["--device", "cuda", "--run-dir", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "CUDA is not available" in err[0]


# --- safe checkpoints (issue 21) -------------------------------------------------------------


class _RunsCode:
    def __init__(self, marker):
        self.marker = marker

    def __reduce__(self):
        import os

        return (os.system, (f"touch {self.marker}",))


def test_crafted_pickle_in_resume_does_not_run_and_fails_in_one_line(tmp_path, capsys):
    run = tmp_path / "run"
    run.mkdir()
    marker = tmp_path / "ran"
    torch.save({"model": _RunsCode(marker)}, run / "resume.pt")
    assert train_main(["--variant", "pomo", "--size", "n12-m3", "--run-dir", str(run), "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert not marker.exists()
    assert len(err) == 1 and "resume.pt" in err[0] and "refused" in err[0]
    # and the committed-weights loader refuses the same file
    from solvers.mmfl.checkpoints import CheckpointError

    with pytest.raises(CheckpointError, match="refused"):
        load_weights(run / "resume.pt")
    assert not marker.exists()


def test_real_resume_checkpoint_loads_as_plain_data(tmp_path):
    _train(tmp_path / "r", "--max-batches", "1")
    state = load_resume(tmp_path / "r" / "resume.pt")
    assert state["step"] == 1 and "optimizer" in state and "generator" in state


# --- cards, fairness notes, learning curve ---------------------------------------------------


def test_training_budget_of_old_and_new_cards():
    from solvers.mmfl.checkpoints import training_budget

    old = {"n": 50, "m": 10, "instances_seen": 9600, "init_from": {"n": 20, "m": 4, "instances_seen": 32000}}
    assert training_budget(old) == {"n50-m10": 9600, "n20-m4": 32000}
    new = {
        "n": 50,
        "m": 10,
        "instances_seen": 14400,
        "init_from": {"n": 50, "m": 10, "instances_seen": 9600, "instances_by_size": training_budget(old)},
    }
    assert training_budget(new) == {"n50-m10": 24000, "n20-m4": 32000}


def test_training_note_of_every_committed_model():
    from solvers.mmfl.checkpoints import training_note

    for variant in VARIANTS:
        for n, m in committed_models(variant):
            note = training_note(f"{variant}-n{n}-m{m}")
            assert note["trained_size"] == f"n{n}-m{m}" and note["instances_total"] > 0
            assert note["note"].startswith(f"trained at n{n}-m{m} on ")
    assert training_note("mmfl-n999-m9")["trained_size"] is None


def test_warm_started_export_counts_instances_per_size_and_archives(tmp_path):
    from solvers.mmfl.checkpoints import read_card

    ck = tmp_path / "ck"
    _train(tmp_path / "a", "--max-batches", "2")
    args = ["--variant", "pomo", "--size", "n12-m3", "--export", "--export-dir", str(ck)]
    assert train_main(args + ["--run-dir", str(tmp_path / "a")]) == 0
    _train(tmp_path / "b", "--max-batches", "1", "--init-from", str(ck / "pomo-n12-m3.pt"))
    assert train_main(args + ["--run-dir", str(tmp_path / "b")]) == 0
    card = read_card(ck / "pomo-n12-m3.json")
    assert card["instances_by_size"] == {"n12-m3": 16 + 8}
    assert card["init_from"]["instances_by_size"] == {"n12-m3": 16}
    assert (ck / "history" / "pomo-n12-m3-i16.json").exists()
    assert (ck / "history" / "pomo-n12-m3-i16.log.csv").exists()
    assert train_main(args + ["--run-dir", str(tmp_path / "b")]) == 0  # the same run again
    assert sorted(p.name for p in (ck / "history").iterdir()) == ["pomo-n12-m3-i16.json", "pomo-n12-m3-i16.log.csv"]


def test_learning_curve_gaps_and_trend(tmp_path):
    from solvers.mmfl.checkpoints import write_card
    from solvers.mmfl.learning_curve import curve_rows, fit_trend
    from solvers.mmfl.validation import optima_path

    ck, opt = tmp_path / "ck", tmp_path / "opt"
    ck.mkdir()
    opt.mkdir()
    with optima_path(20, 4, opt).open("w") as fh:
        fh.write("index,cost,status,cpu_s\n" + "".join(f"{i},2.0,optimal,0\n" for i in range(256)))
    write_card(ck / "pomo-n20-m4.json", {"variant": "pomo", "n": 20, "m": 4, "instances_seen": 4000})
    # gap = 10% * (x / 1000)^-0.5 exactly
    seen = [0, 1000, 2000, 3000, 4000]
    gaps = [50.0] + [10.0 * (x / 1000) ** -0.5 for x in seen[1:]]
    (ck / "pomo-n20-m4.log.csv").write_text(
        "instances_seen,val_len\n" + "".join(f"{x},{2.0 * (1 + g / 100)}\n" for x, g in zip(seen, gaps))
    )
    rows = curve_rows(ck, opt)
    assert [r["instances_at_size"] for r in rows] == seen
    assert [r["gap_pct"] for r in rows] == pytest.approx(gaps, rel=1e-4)
    assert [r["in_fit"] for r in rows] == [0, 0, 1, 1, 1]
    _a, b = fit_trend(rows)
    assert b == pytest.approx(-0.5, abs=1e-3)
    # without all 256 optima proven there is no reference: no rows
    optima_path(20, 4, opt).write_text("index,cost,status,cpu_s\n0,2.0,feasible,0\n")
    assert curve_rows(ck, opt) == []


def test_latency_and_throughput_are_recorded_and_rendered(tmp_path):
    """One call per instance and padded batches give the same tours (so the same mean cost);
    the rendered table has a column per batch and says which figure is a throughput."""
    import pandas as pd

    from solvers.mmfl import latency

    out = tmp_path / "results" / "mmfl" / "latency_throughput.csv"
    argv = [
        "--settings",
        "greedy-x1",
        "--families",
        "n20-m4",
        "--batches",
        "1,3",
        "--instances",
        "3",
        "--out",
        str(out),
    ]
    assert latency.main(argv) == 0
    frame = pd.read_csv(out)
    assert list(frame["batch"]) == [1, 3] and set(frame["instances"]) == {3}
    assert frame["mean_cost"].iloc[0] == pytest.approx(frame["mean_cost"].iloc[1], rel=1e-12)
    assert (frame["per_instance_ms"] > 0).all() and set(frame["device"]) == {"cpu"}
    built, notes = latency.artifacts(tmp_path)
    assert notes == [] and [a.path for a in built] == [latency.MARKDOWN]
    text = built[0].text
    assert "| greedy-x1 | n20-m4 |" in text and "batch 3" in text and "throughput" in text
    assert latency.artifacts(tmp_path / "elsewhere") == (
        [],
        [f"{latency.MARKDOWN}: {latency.CSV} is not recorded (`{latency.COMMAND}`)"],
    )


def test_latency_refuses_unknown_settings_and_families(capsys):
    from solvers.mmfl import latency

    for argv in (["--settings", "greedy-x3"], ["--families", "n21-m4"], ["--batches", "1,x"], ["--batches", "0"]):
        with pytest.raises(SystemExit) as exc:
            latency.main(argv)
        assert exc.value.code == 2
    assert "greedy-x3" in capsys.readouterr().err
