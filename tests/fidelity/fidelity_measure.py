"""The print simulator's measure: how much of an opaque object's fine shading a print shows.

For a render X of a print and a render O of the same mesh, opaque, under the same light and
view: luminance Y, its high-pass part hp(Y) = Y - G_s(Y) for a Gaussian of s mm (0.5, 1 and
2 mm bands), taken inside the object's silhouette only, and
  E = ||hp(X) - hp(O)|| / ||hp(O)||     (0: the print shows the opaque object's detail exactly)
  amplitude = ||hp(X)|| / ||hp(O)||    (1: as much detail contrast as the opaque object)
of the noise-free images. The low-pass G_s is a normalised convolution over the silhouette,
G(Y m) / G(m) for the mask m, so the dark background never leaks into the object's border.
Pixels within 2 px of the silhouette (partly covered, antialiased) are left out.

Path-traced renders of scattering material are noisy, and at fine bands the pixel noise is as
large as the detail. The squared norms are therefore estimated without bias from two
renders of each image with different seeds, whose noise is independent: ||a||^2 is estimated by
<a1, a2>, the inner product of the two renders' high-pass parts. The noise then averages out
over the pixels instead of adding to E. The estimate's own uncertainty from the render noise
is `error_se`, propagated from the per-pixel noise that the two seeds' difference shows;
`seed_noise` is the cruder figure: E between the two seeds of the plain print, i.e. the
per-pixel noise against the detail.
Plain numpy, no SciPy.
"""

import numpy as np

BANDS_MM = (0.5, 1.0, 2.0)
BLOCK_PX = 24


def luminance(rgba):
    return 0.2126 * rgba[..., 0] + 0.7152 * rgba[..., 1] + 0.0722 * rgba[..., 2]


def _blur_matrix(n, sigma_px):
    """The n x n matrix of a 1-D Gaussian convolution truncated at 4 sigma, zero outside."""
    radius = max(1, int(np.ceil(4 * sigma_px)))
    x = np.arange(-radius, radius + 1, dtype=np.float64)
    kernel = np.exp(-0.5 * (x / sigma_px) ** 2)
    kernel /= kernel.sum()
    offsets = np.arange(n)[:, None] - np.arange(n)[None, :]
    inside = np.abs(offsets) <= radius
    return np.where(inside, kernel[np.clip(offsets + radius, 0, 2 * radius)], 0.0)


def gaussian_blur(image, sigma_px):
    """Separable Gaussian, truncated at 4 sigma, zero outside the image (as two matrix
    products: the same sums as np.convolve's "same" mode, a hundred times faster)."""
    h, w = image.shape
    return _blur_matrix(h, sigma_px) @ image @ _blur_matrix(w, sigma_px).T


def erode(mask, pixels):
    out = mask.copy()
    for _ in range(pixels):
        shrunk = out.copy()
        shrunk[1:, :] &= out[:-1, :]
        shrunk[:-1, :] &= out[1:, :]
        shrunk[:, 1:] &= out[:, :-1]
        shrunk[:, :-1] &= out[:, 1:]
        out = shrunk
    return out


def object_mask(rgba):
    return rgba[..., 3] > 0.999


def high_pass(y, mask, sigma_px):
    m = mask.astype(np.float64)
    low = gaussian_blur(y * m, sigma_px) / np.maximum(gaussian_blur(m, sigma_px), 1e-9)
    return (y - low) * m


def block_sums(values, inner):
    """Sums of values over BLOCK_PX x BLOCK_PX blocks, inside `inner` only, as a flat array."""
    h, w = values.shape
    v = np.where(inner, values, 0.0)
    hb, wb = -(-h // BLOCK_PX), -(-w // BLOCK_PX)
    padded = np.zeros((hb * BLOCK_PX, wb * BLOCK_PX))
    padded[:h, :w] = v
    return padded.reshape(hb, BLOCK_PX, wb, BLOCK_PX).sum(axis=(1, 3)).ravel()


class Comparison:
    """E and amplitude per band for one print against its opaque reference, from two seeds of
    each; several views add up as one image (their blocks pooled)."""

    def __init__(self):
        keys = ("diff", "ref", "print", "diff_var", "ref_var", "print_var", "seed")
        self.blocks = {b: {k: [] for k in keys} for b in BANDS_MM}

    def add(self, prints, opaques, mm_per_px):
        """prints, opaques: two rgba renders each (seeds 1 and 2) of the same view."""
        (x1, x2), (o1, o2) = prints, opaques
        mask = object_mask(o1) & object_mask(x1)
        inner = erode(mask, 2)
        for band in BANDS_MM:
            sigma_px = band / mm_per_px
            hx1, hx2, ho1, ho2 = (high_pass(luminance(i), mask, sigma_px) for i in (x1, x2, o1, o2))
            b = self.blocks[band]
            for key, (a1, a2) in (("diff", (hx1 - ho1, hx2 - ho2)), ("ref", (ho1, ho2)),
                                  ("print", (hx1, hx2))):
                b[key].append(block_sums(a1 * a2, inner))
                # Per pixel, (a1 - a2)^2 / 2 estimates the noise variance s2 of one render and
                # a1 a2 the noise-free square; the cross product's variance is then about
                # 2 a^2 s2 + s2^2 (independent pixels).
                s2 = 0.5 * (a1 - a2) ** 2
                b[key + "_var"].append(block_sums(2 * np.maximum(a1 * a2, 0) * s2 + s2 ** 2, inner))
            b["seed"].append(block_sums((hx1 - hx2) ** 2, inner))

    def _sums(self, band):
        return {k: np.concatenate(v) for k, v in self.blocks[band].items()}

    @staticmethod
    def _ratio(num, den):
        return float(np.sqrt(max(num, 0.0) / den)) if den > 0 else float("nan")

    def error(self, band):
        s = self._sums(band)
        return self._ratio(s["diff"].sum(), s["ref"].sum())

    def amplitude(self, band):
        s = self._sums(band)
        return self._ratio(s["print"].sum(), s["ref"].sum())

    def error_se(self, band):
        """The standard error of error(band) from the render noise alone (the two seeds'
        per-pixel differences), by the delta method on the two estimated squared norms."""
        s = self._sums(band)
        d, r = s["diff"].sum(), s["ref"].sum()
        if d <= 0 or r <= 0:
            return float(np.sqrt(max(s["diff_var"].sum(), 0.0) / r)) if r > 0 else float("nan")
        relative = np.sqrt(s["diff_var"].sum() / d ** 2 + s["ref_var"].sum() / r ** 2)
        return float(0.5 * np.sqrt(d / r) * relative)

    def seed_noise(self, band):
        """The crude noise figure: ||hp(X1) - hp(X2)|| / ||hp(O)||."""
        s = self._sums(band)
        return self._ratio(s["seed"].sum(), s["ref"].sum())
