"""Comparing a campaign's summary with the runs done one by one."""

from __future__ import annotations

import numpy as np
import pandas as pd

#: Headline fields compared with the runs done one by one.  Both come from the same code on the
#: same bytes (H.264 decoding is bit-exact with or without decoder threads); what may differ is
#: the order of floating-point sums when BLAS runs on one thread in a worker and on several in
#: the test process, which moves results at the 1e-15 relative level, and the robust fits'
#: iterations can carry that to about 1e-12.  rtol 1e-9 is far below any physical meaning
#: (1e-9 of a 1 mm ATE is a picometre) and far above rounding.
RTOL = 1e-9
COMPARED = ("time_offset_s", "time_offset_sigma_s", "rotation_rad", "translation_x_m",
            "translation_y_m", "lever_arm_x_m", "lever_arm_y_m", "ate_rmse_m", "ate_max_m",
            "rpe_rmse_m", "odometry_drift_end_m", "cycle1_true_rmse_m", "cycle1_logged_rmse_m")


def assert_same_headline(summary: pd.DataFrame, reference: pd.DataFrame) -> None:
    table = summary.set_index("name")
    for name in reference.index:
        for field in COMPARED:
            np.testing.assert_allclose(float(table.loc[name, field]),
                                       float(reference.loc[name, field]), rtol=RTOL, atol=0,
                                       err_msg=f"{name} {field}")
