"""The studio window's ImGui panels: view, timeline, edit, plots. Every widget change is
a ``"key=value"`` handed to :meth:`StudioApp.set` (so to :func:`studio.state.apply`)."""

from __future__ import annotations

import numpy as np
from imgui_bundle import imgui, implot

from pipeline.core.errors import BadInput
from pipeline.core.skeleton import SEGMENTS

from .plots import LEG_DOFS, du_shown
from .state import TASKS, command_line
from .tasks import captured_steps

FIXED = (
    imgui.WindowFlags_.no_move
    | imgui.WindowFlags_.no_resize
    | imgui.WindowFlags_.no_collapse
    | imgui.WindowFlags_.no_saved_settings
)
RED = imgui.ImVec4(1.0, 0.45, 0.4, 1.0)
AMBER = imgui.ImVec4(1.0, 0.8, 0.3, 1.0)
DOF_NAMES = ("trunk", *LEG_DOFS)
FIT = implot.AxisFlags_.auto_fit


def _window(name: str, x: float, y: float, w: float, h: float) -> None:
    imgui.set_next_window_pos(imgui.ImVec2(x, y))
    imgui.set_next_window_size(imgui.ImVec2(w, h))
    imgui.begin(name, None, FIXED)


def _mark(app, name: str, label: str = "") -> None:
    """Remember the last widget's screen rectangle under ``name`` (less its ``label``,
    drawn to its right: the rectangle of the slider's frame alone)."""
    lo, hi = imgui.get_item_rect_min(), imgui.get_item_rect_max()
    if label:
        hi.x -= imgui.calc_text_size(label).x + imgui.get_style().item_inner_spacing.x
    app.rects[name] = (lo.x, lo.y, hi.x, hi.y)


def _own_clip() -> None:
    """Push a clip rectangle from the cursor to the window's bottom right: what is
    drawn until :func:`imgui.pop_clip_rect` gets a draw command of its own, so that
    its changing (every frame while playing) redraws its box alone (studio.damage)."""
    lo = imgui.get_cursor_screen_pos()
    pos, size = imgui.get_window_pos(), imgui.get_window_size()
    imgui.push_clip_rect(imgui.ImVec2(lo.x - 1, lo.y - 1), pos + size, True)


def ascii_text(text: str) -> str:
    """``text`` in the glyphs of ImGui's built-in font (no Greek, no ellipsis)."""
    for a, b in (("Δu̇", "du'"), ("Δu", "du"), ("Δq", "dq"), ("²", "^2"), ("³", "^3")):
        text = text.replace(a, b)
    return text.replace("…", "...")


def draw_all(app) -> None:
    W, H = imgui.get_io().display_size
    side = max(300.0, 0.3 * W)
    top = 0.5 * H
    timeline = 92.0
    view_panel(app, 0, 0, W - side, top)
    plots_panel(app, 0, top, W - side, H - top - timeline)
    timeline_panel(app, 0, H - timeline, W - side, timeline)
    edit_panel(app, W - side, 0, side, H)


def _fit(tex_w: int, tex_h: int, box_w: float, box_h: float) -> imgui.ImVec2:
    k = min(box_w / tex_w, box_h / tex_h)
    return imgui.ImVec2(tex_w * k, tex_h * k)


def view_panel(app, x, y, w, h) -> None:
    _window("view", x, y, w, h)
    panels = [t for t in (app.video_tex, app.view_tex) if t is not None]
    avail = imgui.get_content_region_avail()
    box_w = (avail.x - 8 * (len(panels) - 1)) / len(panels)
    for i, tex in enumerate(panels):
        if i:
            imgui.same_line()
        # both are drawn at the size shown (from the next frame: studio.window), and
        # shown at their own size, pixel for pixel
        fit = _fit(*app.view_aspect, box_w, avail.y)
        app.view_shown = (int(fit.x), int(fit.y))
        imgui.image(tex.glo, imgui.ImVec2(*tex.size))
        _mark(app, "video" if tex is app.video_tex else "render")
    if app.state.hud:
        # on the foreground list, in a clip rectangle of its own: a new frame's text
        # changes this box alone, not the view window's draw list (studio.damage)
        x0, y0, _, _ = app.rects["render"]
        draw = imgui.get_foreground_draw_list()
        lines = app.picture.hud(app.state.frame).lines
        lo, hi = imgui.ImVec2(x0 + 6, y0 + 6), imgui.ImVec2(x0 + 190, y0 + 12 + 16 * len(lines))
        draw.push_clip_rect(lo, hi)
        draw.add_rect_filled(lo, hi, imgui.IM_COL32(20, 20, 20, 150))
        for k, text in enumerate(lines):
            draw.add_text(imgui.ImVec2(x0 + 12, y0 + 9 + 16 * k), 0xFFEBF0F0, text)
        draw.pop_clip_rect()
    imgui.end()


def timeline_panel(app, x, y, w, h) -> None:
    s = app.state
    _window("timeline", x, y, w, h)
    if imgui.button("pause" if s.playing else "play"):
        app.set(f"playing={not s.playing}")
    _mark(app, "play")
    imgui.same_line()
    if imgui.button("<"):
        app.set(f"frame={max(s.frame - 1, 0)}")
    imgui.same_line()
    if imgui.button(">"):
        app.set(f"frame={min(s.frame + 1, s.n_frames - 1)}")
    imgui.same_line()
    for label, key in (("loop", "loop"), ("ghost", "ghost"), ("HUD", "hud")):
        changed, value = imgui.checkbox(label, getattr(s, key))
        if changed:
            app.set(f"{key}={value}")
        imgui.same_line()
    imgui.set_next_item_width(140)
    changed, speed = imgui.slider_float("speed", s.speed, 0.1, 2.0, "%.2fx")
    if changed:
        app.set(f"speed={speed:.3f}")
    imgui.set_next_item_width(-1)
    t = app.plots.after_time_s[min(s.frame, len(app.plots.after_time_s) - 1)]
    _own_clip()
    changed, frame = imgui.slider_int("##frame", s.frame, 0, s.n_frames - 1, f"frame %d  {t:.2f} s")
    imgui.pop_clip_rect()
    if changed:
        app.set(f"frame={frame}")
    _mark(app, "frame")
    imgui.end()


def _optional_slider(app, key, label, value, lo, hi, fmt, *, default):
    """A checkbox that turns the setting on (at ``default``) or off, and its slider."""
    on, changed_on = value is not None, False
    changed_on, on = imgui.checkbox(f"##{key}_on", on)
    if changed_on:
        app.set(f"{key}={default if on else 'none'}")
    imgui.same_line()
    if value is None:
        imgui.text_disabled(f"{label}: off (auto)" if key.startswith("du") else f"{label}: off")
        return
    imgui.set_next_item_width(-110)
    changed, new = imgui.slider_float(label, value, lo, hi, fmt)
    _mark(app, key, label)
    if changed:
        app.set(f"{key}={new:.6g}")


def _slider(app, key, label, value, lo, hi, fmt="%.3f") -> None:
    imgui.set_next_item_width(-110)
    if isinstance(value, int):
        changed, new = imgui.slider_int(label, value, lo, hi)
    else:
        changed, new = imgui.slider_float(label, value, lo, hi, fmt)
    _mark(app, key, label)
    if changed:
        app.set(f"{key}={new:.6g}" if isinstance(new, float) else f"{key}={new}")


def _scales(app, st) -> None:
    _slider(app, "step_length_scale", "step length x", st.step_length_scale, 0.5, 1.6)
    _slider(app, "rate_scale", "rate x", st.rate_scale, 0.5, 2.0)


def _edit_settings(app, st) -> None:
    _optional_slider(app, "clearance", "clearance m", st.clearance, 0.0, 0.06, "%.3f", default=0.02)
    _scales(app, st)
    result = app.solved.result if app.solved else None
    bounds = getattr(result, "bounds", None)
    _optional_slider(
        app, "du_max", "|du| rad/s2", st.du_max, 20.0, 2000.0, "%.0f",
        default=round(bounds.du_max_radps2) if bounds else 200,
    )  # fmt: skip
    _optional_slider(
        app, "du_rate_max", "|du'| rad/s3", st.du_rate_max, 2e3, 2e5, "%.0f",
        default=round(bounds.du_rate_max_radps3) if bounds else 20000,
    )  # fmt: skip
    _height(app, st)
    for key, label in (("plant_feet", "plant feet"), ("strict", "strict (refuse shortfalls)")):
        changed, on = imgui.checkbox(label, getattr(st, key))
        if changed:
            app.set(f"{key}={on}")


def _height(app, st) -> None:
    height = app.source.motion.skeleton.height_m
    _optional_slider(
        app, "height_m", "height m", st.height_m, 1.0, 2.2, "%.2f", default=round(height, 2)
    )


def _steps(app, st) -> None:
    """``synth --steps``: off (as captured) or a number."""
    changed, on = imgui.checkbox("##steps_on", st.steps is not None)
    if changed:
        app.set(f"steps={captured_steps(app.source.motion) if on else 'none'}")
    imgui.same_line()
    if st.steps is None:
        imgui.text_disabled("steps: as captured")
    else:
        _slider(app, "steps", "steps", st.steps, 1, 24)


def _stairs_settings(app, st) -> None:
    _slider(app, "rise_m", "rise m", st.rise_m, 0.05, 0.25)
    _slider(app, "going_m", "going m", st.going_m, 0.15, 0.6)
    _slider(app, "stair_steps", "steps", st.stair_steps, 1, 16)
    changed, on = imgui.checkbox("down", st.down)
    if changed:
        app.set(f"down={on}")
    _height(app, st)


def _task_choice(app, st) -> None:
    """The task: the edit, or (with a model) ``synth`` / ``stairs``."""
    model = st.model or app.source.model_path
    tasks = list(TASKS) if model or st.task != "edit" else ["edit"]
    imgui.set_next_item_width(-110)
    opened = imgui.begin_combo("task", st.task)
    _mark(app, "task", "task")
    if opened:  # each choice's rectangle kept (``task_<name>``), for scripts to aim at
        for name in tasks:
            clicked, _ = imgui.selectable(name, name == st.task)
            _mark(app, f"task_{name}")
            if clicked and name != st.task:
                app.set(f"task={name}")
        imgui.end_combo()
    if not model:
        imgui.text_disabled("synth, stairs: with a model (run folder's model.json)")
    label = {"edit": "rotosynth edit", "synth": "rotosynth synth", "stairs": "rotosynth stairs"}
    imgui.text(f"{label[st.task]}'s options")


def edit_panel(app, x, y, w, h) -> None:
    st = app.state.settings
    _window("edit", x, y, w, h)
    _task_choice(app, st)
    if st.task == "synth":
        _scales(app, st)
        _steps(app, st)
    elif st.task == "stairs":
        _stairs_settings(app, st)
    else:
        _edit_settings(app, st)
    _solve_status(app)
    _outputs(app)
    imgui.end()


def _solve_status(app) -> None:
    imgui.separator()
    if app.worker.busy:
        app.solving_frames += 1
        imgui.text_colored(AMBER, "solving...")
    elif app.solved is not None:
        imgui.text(f"solved in {app.solved.seconds:.2f} s (request {app.solved.generation})")
    for line in (app.worker.fault, app.error):
        if line:
            imgui.push_text_wrap_pos(0.0)
            imgui.text_colored(RED, ascii_text(line))
            imgui.pop_text_wrap_pos()
    if app.solved is not None and app.solved.result is not None:
        for line in app.solved.result.shortfalls()[:2]:
            imgui.push_text_wrap_pos(0.0)
            imgui.text_colored(AMBER, ascii_text(line))
            imgui.pop_text_wrap_pos()


def _outputs(app) -> None:
    imgui.separator()
    imgui.text("command line")
    motion_path = str(app.source.motion_path) if app.source.motion_path else None
    model_path = str(app.source.model_path) if app.source.model_path else None
    line = command_line(app.state, motion_path=motion_path, model_path=model_path)
    imgui.push_text_wrap_pos(0.0)
    _own_clip()  # it names the frame shown
    imgui.text_wrapped(line)
    imgui.pop_clip_rect()
    imgui.pop_text_wrap_pos()
    if imgui.button("copy"):
        app.notice = app.copy(line)
    _mark(app, "copy")
    imgui.separator()
    if not hasattr(app, "save_path"):
        app.save_path = str(app.source.path.parent / "studio_edited.csv")
    imgui.set_next_item_width(-1)
    _, app.save_path = imgui.input_text("##save", app.save_path)
    for i, kind in enumerate(("csv", "mp4", "bvh", "mot")):
        if i:
            imgui.same_line()
        clicked = imgui.button("save" if kind == "csv" else kind)
        _mark(app, f"save_{kind}")
        if clicked:
            try:
                app.notice = app.save(app.save_path)
                if kind != "csv":
                    app.notice = app.export(app.save_path, kind)
            except BadInput as exc:
                app.error = str(exc)
    if app.notice:
        imgui.text_wrapped(app.notice)


def _finite_runs(values: np.ndarray) -> list[tuple[int, int]]:
    """``[a, b)`` index ranges where ``values`` is finite."""
    ok = np.concatenate([[False], np.isfinite(values), [False]])
    edges = np.flatnonzero(np.diff(ok.astype(np.int8)))
    return list(zip(edges[0::2], edges[1::2], strict=True))


NOW_COLOUR = imgui.IM_COL32(255, 205, 80, 220)


def _now_line(t: float) -> tuple[float, float, float] | None:
    """Inside a plot: the pixel column of time ``t`` and the plot area's top and
    bottom, or None when ``t`` is outside it."""
    x = implot.plot_to_pixels(t, 0.0).x
    pos, size = implot.get_plot_pos(), implot.get_plot_size()
    return (x, pos.y, pos.y + size.y) if pos.x <= x <= pos.x + size.x else None


def _draw_now_lines(columns) -> None:
    """The playback time in each plot, on the foreground list, each line in a clip
    rectangle of its own: playing moves these thin boxes alone (not the plots)."""
    draw = imgui.get_foreground_draw_list()
    for x, top, bottom in columns:
        draw.push_clip_rect(imgui.ImVec2(x - 2, top), imgui.ImVec2(x + 2, bottom))
        draw.add_line(imgui.ImVec2(x, top), imgui.ImVec2(x, bottom), NOW_COLOUR, 1.0)
        draw.pop_clip_rect()


def plots_panel(app, x, y, w, h) -> None:
    p = app.plots
    _window("plots", x, y, w, h)
    if not hasattr(app, "plot_dof"):
        app.plot_dof = DOF_NAMES.index("shank_r")
    imgui.set_next_item_width(120)
    _, app.plot_dof = imgui.combo("angle", app.plot_dof, list(DOF_NAMES))
    avail = imgui.get_content_region_avail()
    size = imgui.ImVec2((avail.x - 16) / 3, avail.y)
    now = float(p.after_time_s[min(app.state.frame, len(p.after_time_s) - 1)])
    columns = []
    dof = DOF_NAMES[app.plot_dof]
    j = SEGMENTS.index(dof)
    if implot.begin_plot("angles", size):
        implot.setup_axes("t s", "deg", FIT, FIT)
        if p.before_deg is not None:
            implot.plot_line("before", p.time_s, np.ascontiguousarray(p.before_deg[:, j]))
        implot.plot_line("after", p.after_time_s, np.ascontiguousarray(p.after_deg[:, j]))
        columns.append(_now_line(now))
        implot.end_plot()
    imgui.same_line()
    if implot.begin_plot("swing clearance", size):
        implot.setup_axes("t s", "m", FIT, FIT)
        for side, c in p.clearance_m.items():
            for a, b in _finite_runs(c):  # one line per swing, same item (colour)
                t = p.after_time_s[a:b]
                implot.plot_line(f"sole {side}", t, np.ascontiguousarray(c[a:b]))
        if app.state.settings.task == "edit" and app.state.settings.clearance is not None:
            implot.plot_inf_lines(
                "target", np.array([app.state.settings.clearance]), implot.InfLinesFlags_.horizontal
            )
        columns.append(_now_line(now))
        implot.end_plot()
    imgui.same_line()
    series, bound = du_shown(p, dof)
    title = f"du vs bound: {dof}" if bound else "du (pick a leg DOF)"
    if app.state.settings.task != "edit":
        title = "du: none (a synthesised motion)"
    if implot.begin_plot(f"{title}###du", size):
        implot.setup_axes("t s", "rad/s2", FIT, 0 if bound else FIT)
        if bound:
            implot.setup_axis_limits(
                implot.ImAxis_.y1, -1.15 * bound, 1.15 * bound, implot.Cond_.always
            )
        for name, values in series:
            implot.plot_line(name, p.time_s, values)
        if bound:
            implot.plot_inf_lines(
                "bound", np.array([-bound, bound]), implot.InfLinesFlags_.horizontal
            )
        columns.append(_now_line(now))
        implot.end_plot()
    imgui.end()
    _draw_now_lines(c for c in columns if c is not None)
