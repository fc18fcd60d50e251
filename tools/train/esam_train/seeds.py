"""Seed lists on the command line: "100-115", "800" or "100,102-104"."""


def parse_seeds(text: str):
    seeds = []
    for part in text.split(","):
        if not part:
            continue
        a, _, b = part.partition("-")
        try:
            seeds += list(range(int(a), int(b or a) + 1))
        except ValueError:
            raise SystemExit(f"bad seed list {text!r} (e.g. 100-115 or 100,102-104)") from None
    if not seeds:
        raise SystemExit(f"seed list {text!r} is empty")
    return seeds
