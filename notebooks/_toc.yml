# Table of contents of the book (Jupyter Book 1, sphinx-external-toc).
# Every page under notebooks/ must be listed: the build runs with warnings as errors, and a
# page that no toctree includes is a warning. Captions map the notebooks to the paper's sections.
format: jb-book
root: index
parts:
  - caption: "The paper, section by section"
    chapters:
      - file: 01_cayley_rotation
        title: "01 — The Cayley rotation (§2, eqs. 2–3)"
      - file: 02_collinearity_and_elimination
        title: "02 — Collinearity, eliminating the centre (§2–3, eqs. 1, 4–7)"
      - file: 03_scale_factor_system
        title: "03 — The scale-factor system (§3, eqs. 8–12)"
      - file: 04_groebner_dixon
        title: "04 — Solving eq. 12: Gröbner, Dixon, Sylvester (§3)"
      - file: 05_rotation_and_centre
        title: "05 — Rotation parameters and centre (§4–5, eqs. 13–16)"
      - file: 08_the_method_end_to_end
        title: "08 — The method end to end (§3–5, eqs. 12–16)"
  - caption: "Beyond the paper"
    chapters:
      - file: 06_code_generation
        title: "06 — Code generation: the solver from the derivation"
      - file: 07_beyond_three_points
        title: "07 — Beyond three points; the claims of §6"
      - file: 09_appendix_solver_engineering
        title: "09 — Appendix: solver engineering"
  - caption: "Using the code"
    chapters:
      - file: reference
      - file: cli
      - file: limits
      - file: real_data
      - file: benchmarks
  - caption: "Reference"
    chapters:
      - file: notation
      - file: errata
      - file: references
      - file: maintaining
