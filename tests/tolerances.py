"""Named tolerances of the test suite (HOUSE_STYLE.md section 5)."""

RTOL_ALGEBRA = 1e-12      # closed-form identities
RTOL_HERMITE = 1e-9       # end points and tangents against the Hermite data
ATOL_ANGLE = 1e-9         # [rad] angles solved exactly
RTOL_QUADRATURE = 1e-10   # closed form against adaptive quadrature
