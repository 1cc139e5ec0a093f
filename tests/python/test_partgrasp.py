"""Tests of the partgrasp Python module: numpy round trips, projection, dataset build/save/load,
categorisation, segmentation against ground truth, and error translation."""

import re

import numpy as np
import pytest

import partgrasp


def random_cloud_arrays(n=200, seed=7):
    rng = np.random.default_rng(seed)
    positions = rng.uniform(-0.05, 0.05, size=(n, 3)).astype(np.float32)
    normals = rng.normal(size=(n, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    normals = normals.astype(np.float32)
    radii = rng.uniform(0.002, 0.004, size=n).astype(np.float32)
    labels = rng.integers(-1, 3, size=n).astype(np.int32)
    return positions, normals, radii, labels


# --- Cloud <-> numpy ------------------------------------------------------------------------


def test_cloud_round_trip_keeps_values_dtypes_and_shapes():
    positions, normals, radii, labels = random_cloud_arrays()
    cloud = partgrasp.Cloud(positions, normals, radii, labels, ["a", "b", "c"])
    assert len(cloud) == 200
    assert cloud.has_labels
    assert cloud.label_names == ["a", "b", "c"]
    for got, want, dtype, shape in [
        (cloud.positions, positions, np.float32, (200, 3)),
        (cloud.normals, normals, np.float32, (200, 3)),
        (cloud.radii, radii, np.float32, (200,)),
        (cloud.labels, labels, np.int32, (200,)),
    ]:
        assert got.dtype == dtype
        assert got.shape == shape
        np.testing.assert_array_equal(got, want)


def test_cloud_arrays_are_views_of_the_cloud_storage():
    positions, normals, radii, labels = random_cloud_arrays()
    cloud = partgrasp.Cloud(positions, normals, radii, labels)
    # The constructor copies in: the caller's array is not aliased.
    assert not np.shares_memory(cloud.positions, positions)
    # Each property is a view of the same C++ plane, not a fresh copy.
    view = cloud.positions
    assert np.shares_memory(view, cloud.positions)
    assert isinstance(view.base, partgrasp.Cloud)
    view[0, 0] = 0.125
    assert cloud.positions[0, 0] == np.float32(0.125)
    cloud.radii[3] = 0.01
    assert cloud.radii[3] == np.float32(0.01)
    # A view keeps the cloud alive after the last reference to it goes.
    radii_view = cloud.radii
    del cloud, view
    assert radii_view[3] == np.float32(0.01)


def test_cloud_converts_float64_and_estimates_missing_normals_and_radii():
    # Points on a sphere: estimated normals point outward (away from the centroid).
    rng = np.random.default_rng(3)
    directions = rng.normal(size=(500, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    cloud = partgrasp.Cloud(0.05 * directions)  # float64 in
    assert cloud.positions.dtype == np.float32
    assert not cloud.has_labels and cloud.labels is None
    np.testing.assert_allclose(np.linalg.norm(cloud.normals, axis=1), 1.0, atol=1e-3)
    outward = np.sum(cloud.normals * directions, axis=1)
    assert np.mean(outward > 0.9) > 0.95
    assert np.all(cloud.radii > 0)


@pytest.mark.parametrize(
    "kwargs, fragment",
    [
        (dict(positions=np.zeros((10, 2), np.float32)), "positions: shape (10, 2)"),
        (dict(positions=np.zeros(30, np.float32)), "positions: shape (30,)"),
        (dict(positions=np.array([["a", "b", "c"]])), "positions: dtype"),
        (
            dict(positions=np.zeros((10, 3), np.float32), normals=np.zeros((9, 3), np.float32)),
            "normals: 9 rows",
        ),
        (dict(positions=np.zeros((10, 3), np.float32), radii=np.ones(11, np.float32)), "radii"),
        (
            dict(positions=np.zeros((10, 3), np.float32), labels=np.zeros(10, np.float32)),
            "labels: dtype",
        ),
        (
            dict(positions=np.zeros((10, 3), np.float32), label_names=["x"]),
            "label_names given without labels",
        ),
    ],
)
def test_wrong_arrays_raise_value_error(kwargs, fragment):
    with pytest.raises(ValueError) as info:
        partgrasp.Cloud(**kwargs)
    assert fragment in str(info.value)


def test_invalid_values_raise_invalid_input():
    positions, normals, radii, labels = random_cloud_arrays(20)
    radii[4] = -1.0
    with pytest.raises(partgrasp.InvalidInput) as info:
        partgrasp.Cloud(positions, normals, radii)
    assert isinstance(info.value, ValueError)
    assert isinstance(info.value, partgrasp.Error)
    assert "surfel 4" in str(info.value)


# --- Loading and projection -----------------------------------------------------------------


def test_builtin_mug_is_labelled_body_and_handle(mug):
    assert len(mug) > 100
    assert mug.label_names == ["body", "handle"]
    assert set(np.unique(mug.labels)) == {0, 1}


def test_project_builtin_shape(mug):
    images = partgrasp.project(mug, views="grid", size=64)
    views = 40
    assert images["mask"].shape == (views, 64, 64) and images["mask"].dtype == np.uint8
    assert images["index"].shape == (views, 64, 64) and images["index"].dtype == np.int32
    assert images["depth"].shape == (views, 64, 64) and images["depth"].dtype == np.float32
    assert images["label"].shape == (views, 64, 64) and images["label"].dtype == np.int16
    assert images["X_WC"].shape == (views, 4, 4) and images["K"].shape == (3, 3)
    mask, index, depth, label = (images[k] for k in ("mask", "index", "depth", "label"))
    np.testing.assert_array_equal(mask == 1, index >= 0)
    assert mask.any(axis=(1, 2)).all(), "every view sees the mug"
    assert np.isinf(depth[index < 0]).all() and np.isfinite(depth[index >= 0]).all()
    assert index.max() < len(mug)
    # The label image is the label of the visible surfel.
    hit = index >= 0
    np.testing.assert_array_equal(label[hit], mug.labels[index[hit]])
    assert (label[~hit] == partgrasp.NO_LABEL).all()
    # Depth is the camera-frame z of the visible surfel's centre, to within its disc.
    v = 0
    X_CW = np.linalg.inv(images["X_WC"][v].astype(np.float64))
    rows, cols = np.nonzero(hit[v])
    p_W = mug.positions[index[v, rows, cols]].astype(np.float64)
    z = p_W @ X_CW[:3, :3].T[:, 2] + X_CW[2, 3]
    assert np.max(np.abs(z - depth[v, rows, cols])) < 2 * mug.radii.max()


def test_project_sphere_views_and_bad_names(mug):
    images = partgrasp.project(mug, views="sphere:6", size=32, centre="ref")
    assert images["mask"].shape == (6, 32, 32)
    with pytest.raises(partgrasp.InvalidInput):
        partgrasp.project(mug, views="nonsense", size=32)
    with pytest.raises(partgrasp.InvalidInput):
        partgrasp.project(mug, backend="no-such-backend", size=32)
    with pytest.raises(partgrasp.InvalidInput):
        partgrasp.project(mug, centre="middle", size=32)


def test_truncated_off_raises_parse_error_naming_the_file(tmp_path):
    path = tmp_path / "broken.off"
    path.write_text("OFF\n4 2 0\n0 0 0\n1 0 0\n0 1")
    with pytest.raises(partgrasp.ParseError) as info:
        partgrasp.load(str(path))
    assert "broken.off" in str(info.value)
    assert isinstance(info.value, ValueError)
    assert isinstance(info.value, partgrasp.Error)
    assert info.value.file.endswith("broken.off")
    # A pathlib.Path is accepted too.
    with pytest.raises(partgrasp.ParseError):
        partgrasp.load(path)


def test_unknown_builtin_raises_invalid_input():
    with pytest.raises(partgrasp.InvalidInput) as info:
        partgrasp.load("builtin:teapot")
    assert "teapot" in str(info.value)


def test_cloud_save_and_load_round_trip(tmp_path, mug):
    path = tmp_path / "mug.pcd"
    mug.save(str(path))
    back = partgrasp.load(str(path))
    np.testing.assert_array_equal(back.positions, mug.positions)
    np.testing.assert_array_equal(back.normals, mug.normals)
    np.testing.assert_array_equal(back.radii, mug.radii)
    np.testing.assert_array_equal(back.labels, mug.labels)
    assert back.label_names == mug.label_names


# --- Parameters -----------------------------------------------------------------------------


def test_params_fields_read_and_write():
    p = partgrasp.params("P1")
    assert (p.image_size, p.dataset_slabs, p.test_slabs, p.views, p.centre) == (
        256,
        5,
        10,
        "grid",
        "paper",
    )
    p.centre = "ref"
    p.image_size = 128
    p.prototypes = 3
    assert (p.centre, p.image_size, p.prototypes) == ("ref", 128, 3)
    p.validate()
    with pytest.raises(partgrasp.InvalidInput):
        p.centre = "middle"
    p.image_size = 4
    with pytest.raises(partgrasp.InvalidInput) as info:
        p.validate()
    assert "image" in str(info.value)
    with pytest.raises(partgrasp.InvalidInput):
        partgrasp.params("P9")
    assert "P5" in partgrasp.param_names()


# --- Dataset, categorisation, segmentation --------------------------------------------------


def test_dataset_properties(builtin_dataset):
    ds = builtin_dataset
    assert ds.categories == ["box", "mug", "sphere", "torus"]
    assert ds.labels("mug") == ["body", "handle"]
    assert ds.num_clouds == 16
    assert ds.num_images == 16 * 40
    assert ds.params.image_size == 128
    assert len(ds.prototypes("mug")) == 2
    with pytest.raises(partgrasp.InvalidInput):
        ds.labels("chair")


def test_dataset_save_load(tmp_path, builtin_dataset):
    path = tmp_path / "builtin.pgds"
    builtin_dataset.save(str(path))
    loaded = partgrasp.Dataset.load(str(path))
    assert loaded.categories == builtin_dataset.categories
    assert loaded.num_images == builtin_dataset.num_images
    for c in loaded.categories:
        assert loaded.labels(c) == builtin_dataset.labels(c)
    assert loaded.params.image_size == 128
    query = partgrasp.load("builtin:torus")
    assert partgrasp.categorize(loaded, query) == partgrasp.categorize(builtin_dataset, query)
    # Not a dataset file: ParseError naming it.
    bad = tmp_path / "bad.pgds"
    bad.write_bytes(b"not a dataset")
    with pytest.raises(partgrasp.ParseError) as info:
        partgrasp.Dataset.load(str(bad))
    assert "bad.pgds" in str(info.value)


def test_categorize_mug(builtin_dataset, mug):
    name, scores = partgrasp.categorize(builtin_dataset, mug)
    assert name == "mug"
    assert set(scores) == {"box", "mug", "sphere", "torus"}
    assert scores["mug"] == min(scores.values())
    name_s, _ = partgrasp.categorize(builtin_dataset, mug, symmetric=True, all_images=True)
    assert name_s == "mug"


def test_segment_mug_against_ground_truth(builtin_dataset, mug):
    result = partgrasp.segment(builtin_dataset, mug)  # categorises first
    assert result["category"] == "mug"
    assert "scores" in result
    labels = result["labels"]
    assert labels.dtype == np.int32 and labels.shape == (len(mug),)
    predicted = np.array(result["label_names"])[labels]
    truth = np.array(mug.label_names)[mug.labels]
    accuracy = np.mean(predicted == truth)
    assert accuracy >= 0.9, accuracy
    assert list(predicted) == result["point_labels"]
    # Both parts are found.
    assert set(predicted) == {"body", "handle"}


def test_segment_with_given_category_and_refinements(builtin_dataset, mug):
    for refine in ("graphcut", "icm", "none"):
        result = partgrasp.segment(builtin_dataset, mug, category="mug", refine=refine)
        assert result["category"] == "mug" and "scores" not in result
        assert result["labels"].shape == (len(mug),)
    with pytest.raises(ValueError):
        partgrasp.segment(builtin_dataset, mug, refine="magic")
    with pytest.raises(
        partgrasp.InvalidInput,
        match=r"category 'chair': the dataset has box, mug, sphere, torus",
    ):
        partgrasp.segment(builtin_dataset, mug, category="chair")


def test_cuda_device_gives_the_cpu_result_or_says_why_not(builtin_dataset, mug):
    info = partgrasp.cuda_device()
    assert set(info) >= {"built", "available", "reason", "name"}
    cpu = partgrasp.categorize(builtin_dataset, mug)
    if info["available"]:
        assert partgrasp.categorize(builtin_dataset, mug, device="cuda") == cpu
        gpu = partgrasp.segment(builtin_dataset, mug, device="cuda")
        assert list(gpu["labels"]) == list(partgrasp.segment(builtin_dataset, mug)["labels"])
    else:
        assert info["reason"]
        with pytest.raises(partgrasp.Unavailable, match=re.escape(info["reason"])):
            partgrasp.categorize(builtin_dataset, mug, device="cuda")
        with pytest.raises(partgrasp.Unavailable):
            partgrasp.segment(builtin_dataset, mug, category="mug", device="cuda")
    with pytest.raises(partgrasp.InvalidInput, match="expected cpu or cuda"):
        partgrasp.categorize(builtin_dataset, mug, device="gpu")


def test_the_cuda_projector_matches_the_cpu_or_says_why_not(mug):
    info = partgrasp.cuda_device()
    assert "cuda" in partgrasp.projector_names()
    if info["available"]:
        gpu = partgrasp.project(mug, backend="cuda", size=64)
        cpu = partgrasp.project(mug, backend="cpu", size=64)
        assert gpu["mask"].shape == cpu["mask"].shape
        assert (gpu["mask"] == cpu["mask"]).all()
    else:
        with pytest.raises(partgrasp.Unavailable, match=re.escape(info["reason"])):
            partgrasp.project(mug, backend="cuda", size=64)
        with pytest.raises(partgrasp.Unavailable, match=re.escape(info["reason"])):
            partgrasp.build_dataset("builtin", backend="cuda")
    with pytest.raises(partgrasp.InvalidInput, match="expected cpu, embree, egl or cuda"):
        partgrasp.build_dataset("builtin", backend="vulkan")


def test_load_query_drops_labels(tmp_path, builtin_dataset, mug):
    path = tmp_path / "mug.ply"
    mug.save(str(path))
    query = partgrasp.load_query(str(path), builtin_dataset)
    assert len(query) == len(mug) and query.labels is None
    assert partgrasp.categorize(builtin_dataset, query)[0] == "mug"


# --- Module-level functions -----------------------------------------------------------------


def test_version_and_threads():
    assert partgrasp.version() == partgrasp.__version__
    assert len(partgrasp.version()) > 0
    before = partgrasp.thread_count()
    partgrasp.set_thread_count(1)
    assert partgrasp.thread_count() == 1
    partgrasp.set_thread_count(0)
    assert partgrasp.thread_count() >= 1
    with pytest.raises(partgrasp.InvalidInput):
        partgrasp.set_thread_count(-1)
    assert before >= 1
    assert "cpu" in partgrasp.projector_names()


def test_error_hierarchy():
    assert issubclass(partgrasp.ParseError, partgrasp.Error)
    assert issubclass(partgrasp.ParseError, ValueError)
    assert issubclass(partgrasp.InvalidInput, ValueError)
    assert issubclass(partgrasp.Unavailable, partgrasp.Error)
    assert issubclass(partgrasp.NoSolution, partgrasp.Error)
    assert not issubclass(partgrasp.Unavailable, ValueError)


def test_concurrent_projection_from_threads(mug):
    # Two Python threads projecting at once (the GIL is released around the C++ call, and
    # project() is const and thread-safe there) get identical images.
    import threading

    results = [None, None]

    def work(i):
        results[i] = partgrasp.project(mug, size=64)["index"]

    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    np.testing.assert_array_equal(results[0], results[1])


# --- generated objects ----------------------------------------------------------------------


def test_synth_families_and_objects():
    assert partgrasp.synth_categories() == ["bottle", "cup", "fourleg", "hammer", "jug", "pan"]
    assert partgrasp.synth_parts("fourleg") == ["torso", "head", "legs", "tail"]
    cup = partgrasp.synth_object("cup", 3)
    assert cup.label_names == ["body", "handle"]
    labels = cup.labels
    assert set(np.unique(labels)) == {0, 1}
    # Metres, upright on the table: the lowest point on z = 0, a cup 7-12 cm tall.
    z = cup.positions[:, 2]
    assert abs(z.min()) < 1e-6 and 0.07 <= z.max() <= 0.121
    again = partgrasp.synth_object("cup", 3)
    assert np.array_equal(cup.positions, again.positions)
    assert not np.array_equal(cup.positions[:100], partgrasp.synth_object("cup", 4).positions[:100])
    with pytest.raises(partgrasp.InvalidInput, match="teapot"):
        partgrasp.synth_object("teapot", 0)


def test_synth_dataset_recognises_an_unseen_member():
    ds = partgrasp.build_dataset("synth:3", categories=["cup", "hammer"])
    query = partgrasp.load_query("synth:hammer:50", ds)
    assert not query.has_labels
    name, scores = partgrasp.categorize(ds, query)
    assert name == "hammer"
    truth = partgrasp.synth_object("hammer", 50)
    result = partgrasp.segment(ds, query)
    names = result["label_names"]
    predicted = np.array([names[l] for l in result["labels"]])
    expected = np.array([truth.label_names[l] for l in truth.labels])
    assert (predicted == expected).mean() > 0.9
