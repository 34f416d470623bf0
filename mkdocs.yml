# The documentation site: `python -m pip install -e ".[docs]"`, then `mkdocs build --strict` (into site/)
# or `mkdocs serve` (http://127.0.0.1:8000). tests/test_docs_site.py builds it in strict mode.
site_name: refimpl
site_description: The reference implementation of the Extended Co-RL-POMDP
docs_dir: docs
site_dir: site
strict: true
use_directory_urls: false  # page.html, not page/: the site works opened from disk
exclude_docs: |
  *.py
theme:
  name: material
  font: false  # no Google Fonts: the site loads nothing from the network (the system's fonts)
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
nav:
  - Home: index.md
  - Tutorial: tutorial.md
  - Equations → functions → tests: equations.md
  - The case-study model: case-study-model.md
  - Register of ambiguities: ambiguities.md
  - Results: results.md
  - Conformance: conformance.md
  - Performance: performance.md
  - The same digits on every machine: determinism.md
  - Security: security.md
  - Architecture: architecture.md
  - API reference:
      - api/index.md
      - §II-A The POMDP: api/pomdp.md
      - §II-B Independent learners: api/learning.md
      - §II-C Consensus: api/consensus.md
      - §III-A Sub-environments and ASRP: api/subenvironments.md
      - §III-B Distributing the agents: api/distribution.md
      - §III-C Completing the mission: api/completion.md
      - §IV The case study: api/case-study.md
      - Readings and options: api/readings.md
      - §III over §IV One mission: api/mission.md
      - §IV-A Evaluation and figures: api/evaluation.md
      - Stored policies: api/policy-store.md
      - The vectorised twin: api/fast.md
      - The sensitivity study: api/sensitivity.md
      - The PettingZoo environment: api/parallel-env.md
      - The replay page: api/show.md
      - Conformance vectors and harness: api/conformance.md
      - Conformance harness: api/conformance-harness.md
      - Conformance cases: api/conformance-cases.md
      - Conformance internals: api/conformance-internals.md
      - Calling an adapter: api/conformance-calls.md
      - The command line: api/cli.md
markdown_extensions:
  - attr_list
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
plugins:
  - search
  - autorefs
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            extensions:
              - docs/api/griffe_links.py
            docstring_style: null
            filters: public
            members_order: source
            show_source: true
            show_root_heading: true
            show_root_full_path: true
            show_if_no_docstring: true
            show_signature_annotations: true
            separate_signature: true
            merge_init_into_class: true
            heading_level: 2
hooks:
  - docs/api/anchors.py
  - docs/api/offline.py
  - docs/api/replay.py
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
