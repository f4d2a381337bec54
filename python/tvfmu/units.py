"""The two values of g in this package, each used on purpose.

``STANDARD_GRAVITY`` is the conventional 9.80665 m/s2: the FMU's display unit "g" (the factor
of ``<DisplayUnit name="g">`` in modelDescription.xml), what an importer shows when it plots
``latac`` in g.

``PAPER_GRAVITY`` is the paper's 9.81 m/s2, which is also the FMU's default ``gravity``. Wherever
we compare with Purdy & Wormell (2003) -- "latac [g]" in the table, the figures, the bands, the
0.3 g fit limit -- a lateral acceleration in g is latac / 9.81: the ratio to the vehicle's own g,
which is what bounds it by the friction coefficient (latac / g <= mu), and how the paper's
figures were drawn. The two differ by 0.035 %.
"""

STANDARD_GRAVITY = 9.80665  # m/s2
PAPER_GRAVITY = 9.81  # m/s2
