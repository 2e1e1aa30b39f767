# slam_bench as a SLAM project's regression gate, for GitHub Actions: copy this file to
# .github/workflows/ and examples/ci/ with it (or point CONFIG/THRESHOLDS at your own).
# A push to main benchmarks main and keeps the results as the baseline (an artifact); a pull
# request benchmarks the change, compares it with that baseline (`slam-bench compare`), fails
# when a threshold is crossed, and publishes the JUnit report as a check and the Markdown as a
# comment and in the job summary. docs/compare.md §5 explains it step by step.
name: slam-bench
on:
  push:
    branches: [main]
  pull_request:

permissions:
  contents: read
  actions: read          # gh run download: main's baseline artifact
  checks: write          # the JUnit report as a check run
  pull-requests: write   # the Markdown as a pull-request comment

env:
  CONFIG: examples/ci/benchmark.yaml
  THRESHOLDS: examples/ci/thresholds.yaml
  BASELINE: baseline
  OUTPUT: candidate
  ROS_AUTOMATIC_DISCOVERY_RANGE: LOCALHOST   # ROS traffic stays on the runner

jobs:
  benchmark:
    runs-on: ubuntu-latest
    container: debian:12   # what scripts/setup-env.sh installs for
    steps:
      - id: tools
        name: Tools the container lacks
        run: |
          apt-get update -qq
          DEBIAN_FRONTEND=noninteractive apt-get install -y -qq git make python3 python3-venv \
            ca-certificates gh chromium >/dev/null
      - id: checkout
        uses: actions/checkout@v4
      - id: setup
        name: Install slam_bench
        run: |
          git config --global --add safe.directory "$GITHUB_WORKSPACE"
          ./scripts/setup-env.sh
          echo "$GITHUB_WORKSPACE/.venv/bin" >> "$GITHUB_PATH"
      - id: baseline
        name: Fetch the baseline (main's last benchmark)
        if: github.event_name == 'pull_request'
        env:
          GH_TOKEN: ${{ github.token }}
          GH_REPO: ${{ github.repository }}
        run: |
          run_id=$(gh run list --workflow slam-bench-gate.yml --branch main --event push \
            --status success --limit 1 --json databaseId --jq '.[0].databaseId // empty')
          if [ -n "$run_id" ]; then
            gh run download "$run_id" --name slam-bench-baseline --dir "$BASELINE"
          fi
      - id: gate
        name: Benchmark and gate
        run: examples/ci/benchmark-gate.sh
      - id: summary
        name: Comparison in the job summary
        if: always() && github.event_name == 'pull_request'
        run: |
          if [ -f "$OUTPUT/compare/compare.md" ]; then
            cat "$OUTPUT/compare/compare.md" >> "$GITHUB_STEP_SUMMARY"
          fi
      - id: comment
        name: Comparison as a pull-request comment
        if: always() && github.event_name == 'pull_request'
        env:
          GH_TOKEN: ${{ github.token }}
          GH_REPO: ${{ github.repository }}
          PR: ${{ github.event.pull_request.number }}
        run: |
          if [ -f "$OUTPUT/compare/compare.md" ]; then
            gh pr comment "$PR" --edit-last --body-file "$OUTPUT/compare/compare.md" \
              || gh pr comment "$PR" --body-file "$OUTPUT/compare/compare.md"
          fi
      - id: junit
        name: Gate as test results
        if: always() && github.event_name == 'pull_request'
        uses: mikepenz/action-junit-report@v5
        with:
          report_paths: candidate/compare/junit.xml
          check_name: slam-bench gate
          include_passed: true
      - id: results
        name: Keep the results and the comparison
        if: always()
        uses: actions/upload-artifact@v4
        with:
          name: slam-bench-results
          path: candidate/
      - id: keep-baseline
        name: Keep main's results as the next baseline
        if: success() && github.event_name == 'push'
        uses: actions/upload-artifact@v4
        with:
          name: slam-bench-baseline
          path: candidate/
