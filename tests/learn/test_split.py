"""Episode splits."""

from __future__ import annotations

from ambit_lab.learn import split_episodes


def test_splits_share_no_episode_and_cover_all() -> None:
    """Train, validation and test are disjoint and together hold every episode."""
    eps = list(range(0, 200, 3))
    s = split_episodes(eps, (0.8, 0.1, 0.1), seed=4)
    parts = [set(s.train), set(s.val), set(s.test)]
    assert not (parts[0] & parts[1]) and not (parts[0] & parts[2]) and not (parts[1] & parts[2])
    assert parts[0] | parts[1] | parts[2] == set(eps)
    assert len(s.val) == round(0.1 * len(eps))


def test_split_depends_on_seed_not_on_order() -> None:
    """The same set and seed give the same split in any order; another seed another split."""
    eps = list(range(50))
    a = split_episodes(eps, seed=1)
    assert a == split_episodes(list(reversed(eps)), seed=1)
    assert a != split_episodes(eps, seed=2)


def test_small_sets_still_get_validation_and_test() -> None:
    """With three or more episodes, validation and test get at least one each."""
    s = split_episodes([3, 5, 7, 9], seed=0)
    assert len(s.val) == 1 and len(s.test) == 1 and len(s.train) == 2


def test_split_round_trips_through_dict() -> None:
    """The split is recorded as plain lists and reloads equal."""
    s = split_episodes(range(20), seed=3)
    assert type(s).from_dict(s.to_dict()) == s
