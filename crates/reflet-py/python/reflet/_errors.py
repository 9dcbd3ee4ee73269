"""The exceptions reflet raises."""

from __future__ import annotations

from typing import Any


class SceneError(ValueError):
    """A scene (or material, or parameter) that could not be read or built.

    ``str(error)`` is the one-line message the command line prints, e.g.
    ``scenes/cornell.toml:12:13: materials.gold.roughness: 1.5 is not in [0, 1] (help: roughness σ lies
    in [0, 1] (α = σ²))``: the file, line and column where the input has them, what is wrong, what to do.

    Attributes:
        path: the file (or ``<dict>``, ``<string>``, the scene's name for a parameter), as given.
        line: 1-based line of the value, or None (JSON and dicts name the key instead).
        column: 1-based column, or None.
        reason: what is wrong, without the place and the help.
        help: how to fix it, or None.
    """

    def __init__(
        self,
        message: str,
        path: str | None = None,
        line: int | None = None,
        column: int | None = None,
        reason: str | None = None,
        help: str | None = None,
    ) -> None:
        super().__init__(message)
        self.path = path
        self.line = line
        self.column = column
        self.reason = reason if reason is not None else message
        self.help = help

    def __reduce__(self) -> tuple[Any, ...]:
        return (type(self), (str(self), self.path, self.line, self.column, self.reason, self.help))


class RenderInterrupted(KeyboardInterrupt):
    """A render stopped by Ctrl-C (or another exception raised while it ran).

    It is a ``KeyboardInterrupt``, so an uncaught one stops a script as Ctrl-C does; caught, it keeps
    what was rendered, as the command line writes the passes done:

    Attributes:
        image: float32 (H, W, 3) linear image of the passes completed before the interrupt (each pass
            covers the whole image, so it is uniformly converged), or None if none was.
        aovs: dict of the auxiliary images asked for, over the same passes.
        samples_per_pixel: the samples each pixel of ``image`` holds.
        report: the render's report (see ``Scene.render``).
    """

    def __init__(self, message: str, image: Any = None, aovs: dict | None = None, report: dict | None = None):
        super().__init__(message)
        self.image = image
        self.aovs = aovs if aovs is not None else {}
        self.report = report if report is not None else {}
        self.samples_per_pixel = self.report.get("samples_per_pixel", 0)
