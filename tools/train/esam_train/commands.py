"""Running the project's tools (esam, the reference scripts) from the training scripts."""
import subprocess


def run(cmd, echo: bool = False) -> str:
    """Runs cmd and returns its output (stdout and stderr). A failure stops the script with the command and the
    tail of its output. echo: print the command and its output tail (a log to read, as in a ctest)."""
    if echo:
        print("$ " + " ".join(cmd), flush=True)
    res = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if echo:
        print(res.stdout[-6000:], flush=True)
    if res.returncode != 0:
        raise SystemExit(f"command failed ({res.returncode}): {' '.join(cmd)}\n{'' if echo else res.stdout[-3000:]}")
    return res.stdout
