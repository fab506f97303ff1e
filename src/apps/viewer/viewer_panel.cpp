// The viewer's Dear ImGui panel: the frame shown's statistics, the switches that go into the next
// request, the controls and the last edit's message.
#include <algorithm>
#include <fmt/format.h>
#include <vector>

#include "apps/viewer/viewer_ui.h"
#include "imgui.h"

namespace candela::viewer {

void draw_panel(Ui& ui) {
  if (!ui.panel) return;
  ImGuiIO& io = ImGui::GetIO();
  RenderOptions& o = ui.o;
  const Published& shown = ui.shown;
  ImGui::SetNextWindowPos(ImVec2(8, 8), ImGuiCond_FirstUseEver);
  ImGui::SetNextWindowSize(ImVec2(330, 0), ImGuiCond_FirstUseEver);
  ImGui::Begin("Candela", nullptr, ImGuiWindowFlags_AlwaysAutoResize);
  // The frame shown
  if (!ui.status.empty()) ImGui::TextColored(ImVec4(1, 0.8f, 0.3f, 1), "%s...", ui.status.c_str());
  const float render_fps = shown.stats.ms_total > 0 ? float(1000.0 / shown.stats.ms_total) : 0.0f;
  ImGui::Text("display %.0f fps, render %.2f fps (%.0f ms)", double(io.Framerate), double(render_fps), shown.stats.ms_total);
  std::vector<float> ms(ui.frame_ms.begin(), ui.frame_ms.end());
  if (!ms.empty()) ImGui::PlotLines("##ms", ms.data(), int(ms.size()), 0, "frame ms", 0.0f, 2 * *std::max_element(ms.begin(), ms.end()), ImVec2(300, 50));
  if (ui.mode == Mode::Igi) {
    ImGui::Text("%zu VPLs, %zu paths, %zu active lights", shown.stats.vpls, shown.stats.vpl_paths, shown.stats.active_lights);
    ImGui::Text("estimate %.1f ms (%.0f%% of the frame)", shown.stats.ms_estimate,
                shown.stats.ms_total > 0 ? 100 * shown.stats.ms_estimate / shown.stats.ms_total : 0.0);
    ImGui::Text("VPLs kept %.0f%%, PDF change %.3f", 100 * shown.stats.vpls_kept, shown.stats.pdf_change);
    if (ImGui::TreeNode("top lights of the PDF")) {
      for (const auto& [l, p] : shown.top_lights) ImGui::Text("light %u: %.1f%%", l, 100 * p);
      ImGui::TreePop();
    }
  } else {
    ImGui::Text("path tracer: %u spp", shown.spp);
  }
  ImGui::Text("%zu lights switched off", shown.lights_off);
  // The switches
  ImGui::Separator();
  int m = ui.mode == Mode::Igi ? 0 : 1;
  ImGui::RadioButton("IGI", &m, 0);
  ImGui::SameLine();
  ImGui::RadioButton("path tracer (M)", &m, 1);
  ui.mode = m == 0 ? Mode::Igi : Mode::Path;
  bool importance = o.igi.vpl_pdf == VplPdf::Importance;
  if (ImGui::Checkbox("importance VPLs (I; off: original IGI)", &importance)) o.igi.vpl_pdf = importance ? VplPdf::Importance : VplPdf::Power;
  ImGui::Text("interleave");
  for (int n : {1, 3, 5}) {
    ImGui::SameLine();
    ImGui::RadioButton(fmt::format("{}x{}", n, n).c_str(), &o.igi.interleave, n);
  }
  ImGui::Checkbox("discontinuity filter (F)", &o.igi.filter);
  ImGui::Checkbox("refine when still", &o.igi.refine);
  ImGui::Checkbox("temporal reuse", &o.igi.reuse);
  int paths_n = int(o.igi.vpl_paths);
  if (ImGui::SliderInt("VPL paths", &paths_n, 1, 256)) o.igi.vpl_paths = uint32_t(paths_n);
  float alpha = float(o.igi.alpha);
  if (ImGui::SliderFloat("alpha", &alpha, 0.01f, 1.0f)) o.igi.alpha = alpha;
  ImGui::SliderFloat("clamp (m)", &o.igi.clamp_distance, 0.0f, 1.0f);
  ImGui::SliderFloat("resolution", &ui.a.resolution_scale, 0.1f, 1.0f);
  ImGui::SliderFloat("exposure", &ui.a.exposure, -6.0f, 6.0f);
  ImGui::SliderFloat("speed (m/s)", &ui.speed, 0.05f, 50.0f, "%.2f", ImGuiSliderFlags_Logarithmic);
  ImGui::ColorEdit3("paint (C)", ui.paint);
  // The controls and the last edit's message
  ImGui::Separator();
  ImGui::TextWrapped("WASD/arrows walk, Q/E down/up, Shift faster, drag to look, wheel: speed; 1-9 cameras; "
                     "Space play, [ ] scrub; L light under cursor, R room lights, C paint; K screenshot; Tab panel");
  if (!ui.message.empty()) ImGui::TextColored(ImVec4(0.6f, 0.9f, 1, 1), "%s", ui.message.c_str());
  ImGui::End();
}

}  // namespace candela::viewer
