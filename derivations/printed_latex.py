"""The paper's equations 1–16 in its own LaTeX, and the sentence that introduces each.

Typed from the paper (``000_f207845406cde245.txt``, the Hungarian original with its equations in
LaTeX) exactly as printed: term order, layout, line breaks and misprints. Only the equation
number at the end (``\\quad (n)`` or ``\\tag{n}``) and a trailing comma are left off; the
notebooks add the number back. ``hungarian`` is the paper's sentence before the equation,
verbatim; ``english`` is our translation (remarks in square brackets are ours).
``tests/test_printed_latex.py`` checks that every quoted string occurs in the paper.

:mod:`derivations.printed` is the sympy transcription of the same equations; this module is
the paper's own typesetting, for showing the equations *as printed* beside their derivation.

``misprints`` marks, for each equation the verdict registry calls an erratum, the LaTeX
fragments of the quote that are wrong (every occurrence of a fragment is wrong) and their
correction in the paper's notation. The test checks that the marks sit exactly on the terms
and entries the derivation finds wrong.
"""

# Verbatim quotes keep the paper's lines, however long.
# ruff: noqa: E501

from __future__ import annotations

import re
from dataclasses import dataclass


@dataclass(frozen=True)
class Misprint:
    """A misprinted fragment of a quoted equation.

    ``term``: the LaTeX fragment as printed (each occurrence is misprinted); ``correction``:
    what belongs there, in the paper's notation; ``named``: how the verdict registry's
    ``why`` names the term (plain text).
    """

    term: str
    correction: str
    named: str


@dataclass(frozen=True)
class Quote:
    """One printed equation: its LaTeX as printed and the sentence that introduces it."""

    equation: str
    hungarian: str
    english: str
    latex: str
    misprints: tuple[Misprint, ...] = ()


def _z_sign(term: str) -> Misprint:
    """A (λ_i − λ_j)z term whose z belongs to the image vector (x, y, +z): z → −z."""
    return Misprint(term, term[: term.rindex("z")] + "(-z)", "(λ_i−λ_j)z")


_X_IJ = Misprint(r"\lambda_i x_{ij}", r"\lambda_i x_i", "x_{ij}")
_Y_LAMBDA = Misprint(r"(y_i - \lambda_j)^2", r"(\lambda_i - \lambda_j)^2", "(y_i − λ_j)²")
_MOD_TERM = r"(\lambda_i - \lambda_{\text{mod}(i,3)+1})"

MISPRINTS: dict[str, tuple[Misprint, ...]] = {
    "9": (_X_IJ,),
    "10": (_X_IJ,),
    "11": (_Y_LAMBDA,),
    "13": tuple(_z_sign(rf"(\lambda_{i} - \lambda_{j})z") for i, j in ((1, 2), (2, 3), (3, 1))),
    "14": (_z_sign(_MOD_TERM + "z"),),
    "15": (_z_sign(_MOD_TERM + " z"),),
}

_TEXT: dict[str, tuple[str, str, str]] = {
    "1": (
        "Egy képpontnak a perspektív leképzése a tárgykoordináta-rendszerbe Luhmann (2000) alapján az alábbi egyenlettel írható le:",
        "Following Luhmann (2000), the perspective mapping of an image point into the object coordinate system can be written by the following equation:",
        r"\begin{bmatrix} X_p \\ Y_p \\ Z_p \end{bmatrix} = \begin{bmatrix} X_0 \\ Y_0 \\ Z_0 \end{bmatrix} + \lambda_p \mathbf{R} \begin{bmatrix} x_p \\ y_p \\ -z \end{bmatrix}",
    ),
    "2": (
        "Az Awange és Grafarend (2002) tanulmányukban a 3D, 7 paraméteres hasonlósági transzformáció megoldása során az \\mathbf{R} forgatási mátrixot a ferdén szimmetrikus \\mathbf{S} mátrix felhasználásával a következő módon fejezték ki:",
        "In their study of the solution of the 3-D, 7-parameter similarity transformation, Awange and Grafarend (2002) expressed the rotation matrix R with the skew-symmetric matrix S as follows:",
        r"\mathbf{R} = (\mathbf{I}_3 - \mathbf{S})^{-1}(\mathbf{I}_3 + \mathbf{S})",
    ),
    "3": (
        "Az \\mathbf{S} mátrix az a , b és c paraméterekkel az alábbi módon parametrizálható:",
        "The matrix S can be parametrised by the parameters a, b and c as follows:",
        r"\mathbf{S} = \begin{bmatrix} 0 & -c & b \\ c & 0 & -a \\ -b & a & 0 \end{bmatrix}.",
    ),
    "4": (
        "A (2) összefüggés figyelembevételével a (1) egyenletet balról $(\\mathbf{I}_3 - \\mathbf{S})$ mátrixszal balról szorozva adódik a következő formula:",
        "Taking (2) into account and multiplying equation (1) on the left by the matrix (I₃ − S) [the paper says “on the left” twice], the following formula results:",
        r"\begin{bmatrix} 1 & c & -b \\ -c & 1 & a \\ b & -a & 1 \end{bmatrix} \begin{bmatrix} X_p \\ Y_p \\ Z_p \end{bmatrix} = \begin{bmatrix} 1 & c & -b \\ -c & 1 & a \\ b & -a & 1 \end{bmatrix} \begin{bmatrix} X_0 \\ Y_0 \\ Z_0 \end{bmatrix} + \lambda_p \begin{bmatrix} 1 & -c & b \\ c & 1 & -a \\ -b & a & 1 \end{bmatrix} \begin{bmatrix} x_p \\ y_p \\ -z \end{bmatrix}.",
    ),
    "5": (
        "A (4) összefüggést írjuk fel 3 különböző pontra.",
        "Let us write relation (4) for 3 different points.",
        r"""\begin{aligned}
f_1 &:= +X_0 + cY_0 - bZ_0 + \lambda_1 x_1 - c\lambda_1 y_1 - b\lambda_1 z - X_1 - cY_1 + bZ_1 = 0 \\
f_2 &:= -cX_0 + Y_0 + aZ_0 + c\lambda_1 x_1 + \lambda_1 y_1 + a\lambda_1 z + cX_1 - Y_1 - aZ_1 = 0 \\
f_3 &:= +bX_0 - aY_0 + Z_0 - b\lambda_1 x_1 + a\lambda_1 y_1 - \lambda_1 z - bX_1 + aY_1 - Z_1 = 0 \\
f_4 &:= +X_0 + cY_0 - bZ_0 + \lambda_2 x_2 - c\lambda_2 y_2 - b\lambda_2 z - X_2 - cY_2 + bZ_2 = 0 \\
f_5 &:= -cX_0 + Y_0 + aZ_0 + c\lambda_2 x_2 + \lambda_2 y_2 + a\lambda_2 z + cX_2 - Y_2 - aZ_2 = 0 \\
f_6 &:= +bX_0 - aY_0 + Z_0 - b\lambda_2 x_2 + a\lambda_2 y_2 - \lambda_2 z - bX_2 + aY_2 - Z_2 = 0 \\
f_7 &:= +X_0 + cY_0 - bZ_0 + \lambda_3 x_3 - c\lambda_3 y_3 - b\lambda_3 z - X_3 - cY_3 + bZ_3 = 0 \\
f_8 &:= -cX_0 + Y_0 + aZ_0 + c\lambda_3 x_3 + \lambda_3 y_3 + a\lambda_3 z + cX_3 - Y_3 - aZ_3 = 0 \\
f_9 &:= +bX_0 - aY_0 + Z_0 - b\lambda_3 x_3 + a\lambda_3 y_3 - \lambda_3 z - bX_3 + aY_3 - Z_3 = 0
\end{aligned}""",
    ),
    "6": (
        "A vetítési központ koordinátáit a megfelelő egyenletek kivonásával kiküszöbölhetjük:",
        "The coordinates of the projection centre can be eliminated by subtracting the corresponding equations:",
        r"""\begin{aligned}
f_{14} &:= f_1 - f_4 = +\lambda_1 x_1 - \lambda_2 x_2 - c\lambda_1 y_1 + c\lambda_2 y_2 - b(\lambda_1 - \lambda_2)z - X_{12} - cY_{12} + bZ_{12} = 0 \\
f_{25} &:= f_2 - f_5 = +c\lambda_1 x_1 - c\lambda_2 x_2 + \lambda_1 y_1 - \lambda_2 y_2 + a(\lambda_1 - \lambda_2)z + cX_{12} - Y_{12} - aZ_{12} = 0 \\
f_{36} &:= f_3 - f_6 = -b\lambda_1 x_1 + b\lambda_2 x_2 + a\lambda_1 y_1 - a\lambda_2 y_2 - (\lambda_1 - \lambda_2)z - bX_{12} + aY_{12} - Z_{12} = 0 \\
f_{47} &:= f_4 - f_7 = +\lambda_2 x_2 - \lambda_3 x_3 - c\lambda_2 y_2 + c\lambda_3 y_3 - b(\lambda_2 - \lambda_3)z - X_{23} - cY_{23} + bZ_{23} = 0 \\
f_{58} &:= f_5 - f_8 = +c\lambda_2 x_2 - c\lambda_3 x_3 + \lambda_2 y_2 - \lambda_3 y_3 + a(\lambda_2 - \lambda_3)z + cX_{23} - Y_{23} - aZ_{23} = 0 \\
f_{69} &:= f_6 - f_9 = -b\lambda_2 x_2 + b\lambda_3 x_3 + a\lambda_2 y_2 - a\lambda_3 y_3 - (\lambda_2 - \lambda_3)z - bX_{23} + aY_{23} - Z_{23} = 0 \\
f_{71} &:= f_7 - f_1 = +\lambda_3 x_3 - \lambda_1 x_1 - c\lambda_3 y_3 + c\lambda_1 y_1 - b(\lambda_3 - \lambda_1)z - X_{31} - cY_{31} + bZ_{31} = 0 \\
f_{82} &:= f_8 - f_2 = +c\lambda_3 x_3 - c\lambda_1 x_1 + \lambda_3 y_3 - \lambda_1 y_1 + a(\lambda_3 - \lambda_1)z + cX_{31} - Y_{31} - aZ_{31} = 0 \\
f_{93} &:= f_9 - f_3 = -b\lambda_3 x_3 + b\lambda_1 x_1 + a\lambda_3 y_3 - a\lambda_1 y_1 - (\lambda_3 - \lambda_1)z - bX_{31} + aY_{31} - Z_{31} = 0
\end{aligned}""",
    ),
    "7": (
        "ahol az alábbi jelöléseket vezettük be:",
        "where we have introduced the following notation:",
        r"X_{ij} = X_i - X_j, Y_{ij} = Y_i - Y_j, Z_{ij} = Z_i - Z_j, \quad i=1,2,3; \quad j=\text{mod}(i,3)+1.",
    ),
    "8": (
        "Az f_{14}, f_{47}, f_{71} egyenletekből a b paramétert, illetve az f_{25}, f_{58}, f_{82} egyenletekből az a paramétert kifejezve, adódnak az alábbi képletek:",
        "Expressing the parameter b from equations f14, f47, f71, and the parameter a from equations f25, f58, f82, the following formulas result:",
        r"""\begin{aligned}
b &= -\left[\lambda_i x_i - X_{ij} - \lambda_j x_j - c(\lambda_i y_i + Y_{ij} - \lambda_j y_j)\right] / \left[Z_{ij} - (\lambda_i - \lambda_j)z\right] \\
a &= +\left[\lambda_i y_i - Y_{ij} - \lambda_j y_j + c(\lambda_i x_i + X_{ij} - \lambda_j x_j)\right] / \left[Z_{ij} - (\lambda_i - \lambda_j)z\right] \\
& \quad i=1,2,3; \quad j=\text{mod}(i,3)+1.
\end{aligned}""",
    ),
    "9": (
        "Az f_{36}, f_{69}, f_{93} egyenleteket így írhatjuk fel:",
        "Equations f36, f69, f93 can be written thus:",
        r"a(\lambda_i y_i + Y_{ij} - \lambda_j y_j) - b(\lambda_i x_{ij} + X_{ij} - \lambda_j x_j) = Z_{ij} + (\lambda_i - \lambda_j)z, \quad i=1,2,3; \quad j=\text{mod}(i,3)+1.",
    ),
    "10": (
        "Helyettesítsük a (8) egyenleteket a (9) összefüggésekbe, néhány elemi átalakítás után a következő formulákhoz jutunk:",
        "Let us substitute equations (8) into relations (9); after a few elementary transformations we arrive at the following formulas:",
        r"""\begin{aligned}
& (\lambda_i y_i + Y_{ij} - \lambda_j y_j) \left[\lambda_i y_i - Y_{ij} - \lambda_j y_j + c(\lambda_i x_i + X_{ij} - \lambda_j x_j)\right] \\
& + (\lambda_i x_{ij} + X_{ij} - \lambda_j x_j) \left[\lambda_i x_i - X_{ij} - \lambda_j x_j - c(\lambda_i y_i + Y_{ij} - \lambda_j y_j)\right] = \left[Z_{ij}^2 - (\lambda_i - \lambda_j)^2 z^2\right] \\
& \quad i=1,2,3; \quad j=\text{mod}(i,3)+1.
\end{aligned}""",
    ),
    "11": (
        "További egyszerűsítések után az alábbi egyenletek adódnak:",
        "After further simplifications the following equations result:",
        r"(\lambda_i x_i - \lambda_j x_j)^2 + (\lambda_i y_i - \lambda_j y_j)^2 + (y_i - \lambda_j)^2 z^2 = X_{ij}^2 + Y_{ij}^2 + Z_{ij}^2 \quad i=1,2,3; \quad j=\text{mod}(i,3)+1.",
    ),
    "12": (
        "A (11) összefüggéseket részletesen kiírva, az alábbi homogén, másodfokú egyenletrendszer oldandó meg a λ_1 , λ_2 és λ_3 ismeretlenekre:",
        "Writing relations (11) out in detail, the following homogeneous quadratic system of equations has to be solved for the unknowns λ1, λ2 and λ3:",
        r"\begin{aligned} \lambda_1^2(x_1^2 + y_1^2 + z^2) - 2\lambda_1\lambda_2(x_1x_2 + y_1y_2 + z^2) + \lambda_2^2(x_2^2 + y_2^2 + z^2) &= X_{12}^2 + Y_{12}^2 + Z_{12}^2 \\ \lambda_2^2(x_2^2 + y_2^2 + z^2) - 2\lambda_2\lambda_3(x_2x_3 + y_2y_3 + z^2) + \lambda_3^2(x_3^2 + y_3^2 + z^2) &= X_{23}^2 + Y_{23}^2 + Z_{23}^2 \\ \lambda_3^2(x_3^2 + y_3^2 + z^2) - 2\lambda_3\lambda_1(x_3x_1 + y_3y_1 + z^2) + \lambda_1^2(x_1^2 + y_1^2 + z^2) &= X_{31}^2 + Y_{31}^2 + Z_{31}^2. \end{aligned}",
    ),
    "13": (
        "A (6) összefüggések felhasználásával az a , b , c ismeretlen paraméterekre felírhatók az alábbi közvetítő egyenletek:",
        "Using relations (6), the following observation equations [közvetítő egyenletek: the observation equations of a parametric adjustment] can be written for the unknown parameters a, b, c:",
        r"\begin{bmatrix} X_{12} - \lambda_1x_1 + \lambda_2x_2 \\ Y_{12} - \lambda_1y_1 + \lambda_2y_2 \\ Z_{12} - (\lambda_1 - \lambda_2)z \\ X_{23} - \lambda_2x_2 + \lambda_3x_3 \\ Y_{23} - \lambda_2y_2 + \lambda_3y_3 \\ Z_{23} - (\lambda_2 - \lambda_3)z \\ X_{31} - \lambda_3x_3 + \lambda_1x_1 \\ Y_{31} - \lambda_3y_3 + \lambda_1y_1 \\ Z_{31} - (\lambda_3 - \lambda_1)z \end{bmatrix} = \begin{bmatrix} 0 & (\lambda_1 - \lambda_2)z + Z_{12} & -(\lambda_1y_1 - \lambda_2y_2 + Y_{12}) \\ -[(\lambda_1 - \lambda_2)z + Z_{12}] & 0 & \lambda_1x_1 - \lambda_2x_2 + X_{12} \\ \lambda_1y_1 - \lambda_2y_2 + Y_{12} & -(\lambda_1x_1 - \lambda_2x_2 + X_{12}) & 0 \\ 0 & (\lambda_2 - \lambda_3)z + Z_{23} & -(\lambda_2y_2 - \lambda_3y_3 + Y_{23}) \\ -[(\lambda_2 - \lambda_3)z + Z_{23}] & 0 & \lambda_2x_2 - \lambda_3x_3 + X_{23} \\ \lambda_2y_2 - \lambda_3y_3 + Y_{23} & -(\lambda_2x_2 - \lambda_3x_3 + X_{23}) & 0 \\ 0 & (\lambda_3 - \lambda_1)z + Z_{31} & -(\lambda_3y_3 - \lambda_1y_1 + Y_{31}) \\ -[(\lambda_3 - \lambda_1)z + Z_{31}] & 0 & \lambda_3x_3 - \lambda_1x_1 + X_{31} \\ \lambda_3y_3 - \lambda_1y_1 + Y_{31} & -(\lambda_3x_3 - \lambda_1x_1 + X_{31}) & 0 \end{bmatrix} \begin{bmatrix} a \\ b \\ c \end{bmatrix}.",
    ),
    "14": (
        "A fenti egyenletek alapján a külső tájékozás normálmátrixának elemeit az alábbi képletekkel adhatjuk meg:",
        "On the basis of the equations above, the elements of the normal matrix of the exterior orientation can be given by the following formulas:",
        r"""\begin{aligned}
a_{11} &= \sum_{i=1}^3 \left[(\lambda_i y_i - \lambda_{\text{mod}(i,3)+1} y_{\text{mod}(i,3)+1} + Y_{i\text{mod}(i,3)+1})^2 + ((\lambda_i - \lambda_{\text{mod}(i,3)+1})z + Z_{i\text{mod}(i,3)+1})^2 \right] \\
a_{12} &= - \sum_{i=1}^3 (\lambda_i x_i - \lambda_{\text{mod}(i,3)+1} x_{\text{mod}(i,3)+1} + X_{i\text{mod}(i,3)+1}) (\lambda_i y_i - \lambda_{\text{mod}(i,3)+1} y_{\text{mod}(i,3)+1} + Y_{i\text{mod}(i,3)+1}) \\
a_{13} &= - \sum_{i=1}^3 (\lambda_i x_i - \lambda_{\text{mod}(i,3)+1} x_{\text{mod}(i,3)+1} + X_{i\text{mod}(i,3)+1}) ((\lambda_i - \lambda_{\text{mod}(i,3)+1})z + Z_{i\text{mod}(i,3)+1}) \\
a_{22} &= \sum_{i=1}^3 \left[(\lambda_i x_i - \lambda_{\text{mod}(i,3)+1} x_{\text{mod}(i,3)+1} + X_{i\text{mod}(i,3)+1})^2 + ((\lambda_i - \lambda_{\text{mod}(i,3)+1})z + Z_{i\text{mod}(i,3)+1})^2 \right] \\
a_{23} &= - \sum_{i=1}^3 (\lambda_i y_i - \lambda_{\text{mod}(i,3)+1} y_{\text{mod}(i,3)+1} + Y_{i\text{mod}(i,3)+1}) ((\lambda_i - \lambda_{\text{mod}(i,3)+1})z + Z_{i\text{mod}(i,3)+1}) \\
a_{33} &= \sum_{i=1}^3 \left[(\lambda_i x_i - \lambda_{\text{mod}(i,3)+1} x_{\text{mod}(i,3)+1} + X_{i\text{mod}(i,3)+1})^2 + (\lambda_i y_i - \lambda_{\text{mod}(i,3)+1} y_{\text{mod}(i,3)+1} + Y_{i\text{mod}(i,3)+1})^2 \right]
\end{aligned}""",
    ),
    "15": (
        "A külső tájékozás feladatához tartozó normálvektor mátrix-elméleti megfontolásokkal hasonló módon állítható elő:",
        "The normal vector belonging to the exterior orientation problem can be produced in a similar way, by matrix-theoretical considerations:",
        r"2 \begin{bmatrix} \sum_{i=1}^3 [(\lambda_i y_i - \lambda_{\text{mod}(i,3)+1} y_{\text{mod}(i,3)+1}) Z_{i\text{mod}(i,3)+1} - (\lambda_i - \lambda_{\text{mod}(i,3)+1}) z Y_{i\text{mod}(i,3)+1}] \\ \sum_{i=1}^3 [(\lambda_i - \lambda_{\text{mod}(i,3)+1}) z X_{i\text{mod}(i,3)+1} - (\lambda_i x_i - \lambda_{\text{mod}(i,3)+1} x_{\text{mod}(i,3)+1}) Z_{i\text{mod}(i,3)+1}] \\ \sum_{i=1}^3 [(\lambda_i x_i - \lambda_{\text{mod}(i,3)+1} x_{\text{mod}(i,3)+1}) Y_{i\text{mod}(i,3)+1} - (\lambda_i y_i - \lambda_{\text{mod}(i,3)+1} y_{\text{mod}(i,3)+1}) X_{i\text{mod}(i,3)+1}] \end{bmatrix}",
    ),
    "16": (
        "A vetítési központ még ismeretlen $[X_0, Y_0, Z_0]^T$ paramétereit a λ_s méretarány-tényező és a forgatási mátrix a, b és c már meghatározott értékeivel a (1) összefüggés felhasználásával nyerhetjük.",
        "The still unknown parameters [X0, Y0, Z0]ᵀ of the projection centre are obtained from relation (1), with the scale factor λ_s and the already determined values of the rotation parameters a, b and c.",
        r"\begin{bmatrix} X_0 \\ Y_0 \\ Z_0 \end{bmatrix} = \begin{bmatrix} X_s \\ Y_s \\ Z_s \end{bmatrix} - \frac{\lambda_s}{1 + a^2 + b^2 + c^2} \begin{bmatrix} 1 + a^2 - b^2 - c^2 & 2(ab - c) & 2(ac + b) \\ 2(ab + c) & 1 - a^2 + b^2 - c^2 & 2(bc - a) \\ 2(ac - b) & 2(bc + a) & 1 - a^2 - b^2 + c^2 \end{bmatrix} \begin{bmatrix} x_s \\ y_s \\ -z \end{bmatrix}",
    ),
}

#: Every printed equation "1" … "16" as quoted from the paper.
QUOTES: dict[str, Quote] = {
    n: Quote(n, hu, en, tex, MISPRINTS.get(n, ())) for n, (hu, en, tex) in _TEXT.items()
}


def quote(number: str) -> Quote:
    """The quote of printed equation ``number`` ("1" … "16")."""
    number = str(number)
    if number not in QUOTES:
        raise ValueError(f"number: no printed equation {number!r} (expected '1' … '16')")
    return QUOTES[number]


def _replace_terms(q: Quote, wrap) -> str:
    if not q.misprints:
        return q.latex
    by_term = {m.term: m for m in q.misprints}
    pattern = "|".join(re.escape(t) for t in sorted(by_term, key=len, reverse=True))
    return re.sub(pattern, lambda m: wrap(by_term[m.group(0)]), q.latex)


def highlighted(number: str, colour: str = "red") -> str:
    """The printed LaTeX with every misprinted term set in ``colour``."""
    return _replace_terms(quote(number), lambda m: rf"{{\color{{{colour}}}{{{m.term}}}}}")


def corrected(number: str, colour: str = "green") -> str:
    """The printed LaTeX with every misprinted term replaced by its correction, in ``colour``.

    The paper's layout is kept, so the two forms can be compared symbol by symbol.
    """
    return _replace_terms(quote(number), lambda m: rf"{{\color{{{colour}}}{{{m.correction}}}}}")
