/* Three-point space resection (P3P) after Zavoti, generated from the derivation.
 *
 * image[i] = (x_i - x0, y_i - y0): reduced image coordinates of point i (principal point
 *            already subtracted), photogrammetric axes (x right, y up);
 * object[i] = (X_i, Y_i, Z_i);   camera_constant = z > 0.
 * Model (eq. 1): object[i] = centre + lambda_i * R * (x_i, y_i, -z), R image -> object.
 * Writes every physically valid solution (all lambda_i > 0) into rotation[k] (row-major R)
 * and centre[k], k < return value, ordered by increasing lambda_1 (duplicates removed).
 * Returns the number of solutions (0-4); 0 also for invalid input (non-finite values,
 * z <= 0, degenerate configurations). No allocation, no global state, thread-safe.
 */
int resection_p3p(const double image[3][2], const double object[3][3], double camera_constant,
                  double rotation[4][3][3], double centre[4][3]);

/* resection_p3p, and with scales != NULL also the scale factors (lambda_1, lambda_2,
 * lambda_3) of eq. 1 of solution k in scales[k] (for the image vectors (x_i, y_i, -z)). */
int resection_p3p_scales(const double image[3][2], const double object[3][3],
                         double camera_constant, double rotation[4][3][3], double centre[4][3],
                         double scales[4][3]);

/* resection_p3p on n problems at once: problem i reads image[i], object[i] and
 * camera_constant[i], and writes count[i] solutions (0-4) into rotation[i] and centre[i] in
 * the order and with the values of resection_p3p (what slots >= count[i] hold is unspecified).
 * The common case is solved for blocks of problems side by side (vectorisable loops over
 * the problems); a problem that needs a rare path (near-double roots, fallbacks) is solved
 * by resection_p3p alone. Returns 0, or -1 for n < 0 (nothing written). */
int resection_p3p_batch(long n, const double (*image)[3][2], const double (*object)[3][3],
                        const double *camera_constant, double (*rotation)[4][3][3],
                        double (*centre)[4][3], int *count);

/* resection_p3p_batch, and with scales != NULL also the scale factors of each solution in
 * scales[i][k] (as resection_p3p_scales). */
int resection_p3p_batch_scales(long n, const double (*image)[3][2],
                               const double (*object)[3][3], const double *camera_constant,
                               double (*rotation)[4][3][3], double (*centre)[4][3],
                               double (*scales)[4][3], int *count);
