"""Bad input that a new user met (core review): a ValueError that names the argument,
never a raw numpy message, a TypeError or a message about an argument the user did not pass."""

from __future__ import annotations

import numpy as np
import pytest

from addon.core import CatmullRom, KochanekBartels

PTS = np.array([[0.0, 0, 0], [1, 2, 0], [3, 3, 1], [4, 0, 1]])


@pytest.mark.parametrize("name", ["tension", "continuity", "bias"])
@pytest.mark.parametrize("bad", [np.nan, np.inf, [0.0, np.nan, 0.2, 0.0]])
def test_tcb_parameters_are_named_when_not_finite(name, bad):
    with pytest.raises(ValueError, match=f"^{name}: must be finite"):
        KochanekBartels(PTS, **{name: bad})


@pytest.mark.parametrize("t", ["a", 1j, [0.5, "x"]])
def test_parameters_that_are_not_real_numbers(t):
    with pytest.raises(ValueError, match="parameters must be real numbers"):
        CatmullRom(PTS)(t)


def test_transform_offset_of_the_wrong_size():
    with pytest.raises(ValueError, match=r"offset: expected 3 coordinates, got shape \(2,\)"):
        CatmullRom(PTS).transformed(np.eye(3), [1, 2])
