"""What the tests check of a refused command: one line, exit 2, naming every culprit."""


def one_error(status: int, err: str, *culprits: str) -> str:
    """The one error line (exit 2) of ``uwrctl``, naming every culprit."""
    assert status == 2, (status, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("uwrctl: error: "), err
    for culprit in culprits:
        assert culprit in lines[0], (culprit, lines[0])
    return lines[0]
