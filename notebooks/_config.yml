# Book configuration (Jupyter Book 1). Build: jupyter-book build notebooks --all -W
# The notebooks are rendered as committed, outputs included; nothing is executed.
title: "Three-point space resection without iteration"
author: "the resection project"
copyright: "2026"
logo: ""
only_build_toc_files: false  # a page missing from _toc.yml is a warning, hence an error
exclude_patterns: [_build, _ext, "**.ipynb_checkpoints", README.md]

execute:
  execute_notebooks: "off"

parse:
  myst_enable_extensions: [amsmath, dollarmath, colon_fence, deflist]

bibtex_bibfiles: [references.bib]

html:
  use_repository_button: false
  use_issues_button: false
  use_edit_page_button: false
  use_multitoc_numbering: false
  home_page_in_navbar: true
  comments:
    hypothesis: false
    utterances: false

launch_buttons:
  notebook_interface: classic
  binderhub_url: ""
  colab_url: ""
  jupyterhub_url: ""
  thebe: false

sphinx:
  local_extensions:
    resection_book: _ext
  config:
    # MathJax 3 from the build itself (copied by resection_book from django-static-mathjax).
    mathjax_path: mathjax/tex-chtml-full.js
    # Markdown links to a section resolve, e.g. [eq. 9](errata.md#eq-9)
    myst_heading_anchors: 3
    bibtex_reference_style: author_year
    bibtex_default_style: unsrt
    html_show_sourcelink: false
    html_copy_source: false
    html_context:
      default_mode: light  # unset, the theme logs "invalid theme mode" on every page
    html_theme_options:
      use_download_button: false
      use_fullscreen_button: false
      search_bar_text: "Search the book…"
