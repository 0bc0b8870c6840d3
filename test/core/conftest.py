"""Seeded data factories shared by the mixture and GMR tests."""
import numpy as np
import pytest


def make_mixture(rng, n_components, n_features, spread=3.0):
    """Random mixture: weights on the simplex, means ~ N(0, spread^2), well-conditioned SPD."""
    weights = rng.dirichlet(np.ones(n_components))
    means = spread * rng.normal(size=(n_components, n_features))
    a = rng.normal(size=(n_components, n_features, n_features))
    covariances = a @ a.transpose(0, 2, 1) / n_features + 0.2 * np.eye(n_features)
    return weights, means, covariances


def sample_mixture(rng, weights, means, covariances, n_samples):
    """Draw n_samples from a mixture (component counts from a multinomial)."""
    counts = rng.multinomial(n_samples, weights)
    parts = [rng.multivariate_normal(m, c, size=n) for m, c, n in zip(means, covariances, counts)]
    return np.concatenate(parts, axis=0)


def letter_joint_data(folder, letter="B", n_demos=10):
    """Joint [phase, position] points of a 2D letter of ``folder``: (n_demos * 200, 3).

    A simple stand-in for the DMP's [s, f] data: the phase s = exp(-4.6 x), x = t / T, as
    the input and the two positions as outputs.
    """
    with np.load(folder / f"{letter}.npz") as data:
        pos = data["pos"][:n_demos]                         # (n_demos, 2, 200)
    n_steps = pos.shape[2]
    phase = np.exp(-4.6 * np.linspace(0.0, 1.0, n_steps))
    rows = [np.column_stack([phase, demo.T]) for demo in pos]
    return np.concatenate(rows, axis=0)


@pytest.fixture
def one_blas_thread():
    """One BLAS/OpenMP thread: on a loaded 2-core machine the threaded scikit-learn references
    spend most of their time synchronising threads (use with ``pytest.mark.usefixtures``)."""
    from threadpoolctl import threadpool_limits

    with threadpool_limits(1):
        yield


@pytest.fixture
def rng():
    return np.random.default_rng(0)


@pytest.fixture(scope="session")
def mixture_factory():
    """The :func:`make_mixture` factory (fixtures cannot be imported as functions)."""
    return make_mixture


@pytest.fixture(scope="session")
def sampler():
    """The :func:`sample_mixture` factory."""
    return sample_mixture


@pytest.fixture(scope="session")
def letter_b(letters_folder):
    """Letter B's joint [phase, position] data (:func:`letter_joint_data`), (2000, 3); skipped
    (``letters_folder``) when the letters are absent."""
    return letter_joint_data(letters_folder, "B")


@pytest.fixture(scope="session")
def letter_b_demos(letters_folder):
    """Letter B's first 10 demonstrations: a list of (200, 2) position arrays; skipped
    (``letters_folder``) when the letters are absent."""
    from pndmp_core.datasets import load_letters

    return [y for _, y in load_letters("B", data_dir=letters_folder, n_demos=10)]
