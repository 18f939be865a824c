"""Case ``hybrid-actuator`` (placeholder until the comparison is written)."""

PAPER = {}


def comparison(run):
    return []
