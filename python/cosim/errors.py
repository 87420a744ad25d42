"""The fmpy master's two failures and its exit codes (those of `harness run`)."""

EXIT_OK, EXIT_OUTPUT, EXIT_INPUT, EXIT_SIMULATION, EXIT_STRICT = 0, 1, 2, 3, 4


class ScenarioError(Exception):
    """Bad input (exit code 2): names the file and the field."""

    exit_code = EXIT_INPUT


class SimulationError(Exception):
    """The run stopped: a failed FMU call (exit code 3; names the FMU, the call and the
    time) or a delay or signal that cannot be evaluated (exit code 2, as the harness)."""

    def __init__(self, message: str, exit_code: int = EXIT_SIMULATION):
        super().__init__(message)
        self.exit_code = exit_code
