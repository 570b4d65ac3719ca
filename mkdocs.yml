site_name: pytest-drt
site_description: Falsify robot path planners with Dynamic Random Testing, as a pytest plugin
docs_dir: docs
site_dir: site

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - toc.follow

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: [!relative $config_dir]
      check_paths: true

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Guide:
      - The method: method.md
      - The scenario and your planner: planners.md
      - Verdicts and fail_on: verdicts.md
      - Settings: settings.md
      - Strategies and the paper's experiment: strategies.md
      - Reproductions, regressions, the failure database: reproductions.md
      - Sampling planners: sampling.md
      - Reports: reports.md
      - Scaling out: scaling.md
      - Guarantees: guarantees.md
      - CI recipes: ci.md
      - Without pytest: api.md
      - Architecture: architecture.md
  - Reference:
      - Settings: reference/settings.md
      - Command-line and ini options: reference/options.md
      - Verdict kinds: reference/verdicts.md
      - Strategies: reference/strategies.md
      - Error messages: reference/errors.md
      - Report JSON schema: reference/schema.md
  - Changelog: changelog.md

# every page in the nav, every link and anchor resolved: with --strict a warning fails the build
validation:
  nav:
    omitted_files: warn
    not_found: warn
    absolute_links: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn
