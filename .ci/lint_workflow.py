"""``snakemake --lint`` that accepts the notices the README calls acceptable and fails on anything else.

The compendium runs every rule in the one environment of ``environment.lock`` (README "Environment"), so
Snakemake's per-rule "conda environment or container" notice is expected; any other lint fails.
"""

from __future__ import annotations

import re
import subprocess
import sys

ACCEPTED = {"Specify a conda environment or container for each rule."}
NOTICE = re.compile(r"^    \* (.+):$", flags=re.M)


def main() -> int:
    run = subprocess.run([sys.executable, "-m", "snakemake", "--lint"], capture_output=True, text=True)
    output = run.stdout + run.stderr
    titles = NOTICE.findall(output)
    if run.returncode != 0 and not titles:  # snakemake failed before linting
        sys.stderr.write(output)
        return run.returncode
    other = sorted({t for t in titles if t not in ACCEPTED})
    if other:
        sys.stderr.write(output)
        listed = "".join(f"  {t}\n" for t in other)
        sys.stderr.write(f"\nlint: notices other than the accepted ones:\n{listed}")
        return 1
    print(f"lint: {len(titles)} accepted notices ({'; '.join(sorted(ACCEPTED))}), nothing else")
    return 0


if __name__ == "__main__":
    sys.exit(main())
