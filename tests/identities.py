"""Config hashes for hand-made runs: the current one for a real solver name, so that a test's
runs count as current code (not stale); any other name keeps its given hash."""

from gtspbench.identity.run_key import accepted_now, identity_of


def current_hash(name: str, fallback: str = "h", options: dict | None = None) -> str:
    if accepted_now(name, "{}") is None:
        return fallback
    return identity_of(name, options or {}).config_hash
