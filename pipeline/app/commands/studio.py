"""``rotosynth studio``: the interactive window, or its scripted (headless) form."""

from __future__ import annotations

from ...core.errors import BadInput
from .common import scale_of


def cmd_studio(args) -> int:
    from studio import StudioState, apply, apply_all, open_source, run_scripted

    scripted = args.screenshot is not None or args.save is not None
    if not scripted:
        from studio.window import display_missing

        missing = display_missing()
        if missing:
            raise BadInput(
                f"no display to open the window on ({missing}); for headless use give "
                "--screenshot PNG (and/or --save CSV)"
            )
    height_m, px_per_m, lens = scale_of(args)
    source = open_source(args.source, height_m=height_m, px_per_m=px_per_m, lens=lens)
    state = StudioState(source=str(args.source), n_frames=source.n_frames, settings=source.settings)
    state = apply_all(state, args.set)
    if scripted:  # the frame of the solved motion (a synthesis task's is its own)
        return run_scripted(
            source,
            state,
            screenshot_path=args.screenshot,
            save_path=args.save,
            size=args.size,
            frame=args.frame,
        )
    if args.frame is not None:
        state = apply(state, f"frame={args.frame}")
    from studio.window import run_window

    return run_window(source, state)
