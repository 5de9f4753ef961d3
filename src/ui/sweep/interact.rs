//! The sweep view's interaction: the wheel zooms about the pointer, a drag pans, a right-drag
//! measures (right-click or Esc clears), a click picks the bearing for the A-scan and a
//! double-click resets the view.

use egui::{Rect, Response, Ui};

use super::{SweepState, Xf};

/// Applies this frame's pointer input to the view state.
pub(super) fn interact(
    ui: &Ui,
    resp: &Response,
    rect: Rect,
    range: f64,
    xf: &Xf,
    st: &mut SweepState,
) {
    if resp.hovered() {
        let zoom = ui.input(|i| i.zoom_delta() * (1.0 + i.smooth_scroll_delta().y * 0.002));
        if (zoom - 1.0).abs() > 1e-4
            && let Some(p) = resp.hover_pos()
        {
            let before = xf.to_world(p);
            st.zoom = (st.zoom * zoom).clamp(0.3, 40.0);
            let xf2 = Xf {
                px_per_m: super::disc_scale(rect, range, st.zoom),
                ..*xf
            };
            let after = xf2.to_world(p);
            st.pan_ne[0] += before[0] - after[0];
            st.pan_ne[1] += before[1] - after[1];
        }
    }
    if resp.dragged_by(egui::PointerButton::Primary) {
        let d = resp.drag_delta();
        let a = xf.to_world(rect.center());
        let b = xf.to_world(rect.center() + d);
        st.pan_ne[0] -= b[0] - a[0];
        st.pan_ne[1] -= b[1] - a[1];
    }
    if resp.drag_started_by(egui::PointerButton::Secondary)
        && let Some(p) = ui
            .input(|i| i.pointer.press_origin())
            .or(resp.interact_pointer_pos())
    {
        // From where the button went down, not where the drag was recognised a few pixels on.
        let w = xf.to_world(p);
        st.measure = Some((w, w));
    }
    if resp.secondary_clicked()
        || (resp.hovered() && ui.input(|i| i.key_pressed(egui::Key::Escape)))
    {
        st.measure = None;
    }
    if resp.dragged_by(egui::PointerButton::Secondary)
        && let (Some(p), Some(m)) = (resp.interact_pointer_pos(), st.measure.as_mut())
    {
        m.1 = xf.to_world(p);
    }
    if resp.double_clicked() {
        // A reset, not a pick: the first click of the pair is undone.
        st.zoom = 1.0;
        st.pan_ne = [0.0, 0.0];
        st.selected_bearing = st.before_click;
    } else if resp.clicked()
        && let Some(p) = resp.interact_pointer_pos()
    {
        let w = xf.to_world(p);
        st.before_click = st.selected_bearing;
        st.selected_bearing = Some(crate::geom::bearing_of(w));
    }
}
