// Events reach Dear ImGui as states, one change per frame: a scripted click in one frame still
// presses a button, and typed text lands in a field.
#include <cstring>

#include <gtest/gtest.h>
#include <imgui.h>

#include "engine/ui/imgui_input.hpp"
#include "engine/ui/keys.hpp"

namespace engine::ui {
namespace {

class ImGuiFrames : public ::testing::Test {
 protected:
  void SetUp() override {
    ImGui::CreateContext();
    ImGuiIO& io = ImGui::GetIO();
    io.IniFilename = nullptr;
    io.DisplaySize = {400, 300};
    io.DeltaTime = 1.0f / 60.0f;
    unsigned char* pixels = nullptr;
    int w = 0, h = 0;
    io.Fonts->GetTexDataAsRGBA32(&pixels, &w, &h);  // a font atlas, as a renderer would build
    ImGuiInput::configure(io);
  }
  void TearDown() override { ImGui::DestroyContext(); }

  /// One frame with a window holding a button and a text field; whether the button fired.
  bool frame() {
    input.apply(ImGui::GetIO());
    ImGui::NewFrame();
    ImGui::SetNextWindowPos({0, 0});
    ImGui::SetNextWindowSize({300, 200});
    ImGui::Begin("w");
    const bool pressed = ImGui::Button("press me", {120, 30});
    buttonCentre = {0.5f * (ImGui::GetItemRectMin().x + ImGui::GetItemRectMax().x),
                    0.5f * (ImGui::GetItemRectMin().y + ImGui::GetItemRectMax().y)};
    ImGui::InputText("field", text, sizeof text);
    fieldCentre = {0.5f * (ImGui::GetItemRectMin().x + ImGui::GetItemRectMax().x),
                   0.5f * (ImGui::GetItemRectMin().y + ImGui::GetItemRectMax().y)};
    ImGui::End();
    ImGui::Render();
    return pressed;
  }

  ImGuiInput input;
  ImVec2 buttonCentre, fieldCentre;
  char text[64] = "old";
};

TEST_F(ImGuiFrames, AClickWithinOneFramePressesAButton) {
  frame();
  input.mouseMove(buttonCentre.x, buttonCentre.y);
  input.mouseButton(kMouseLeft, true);
  input.mouseButton(kMouseLeft, false);  // same frame: applied in the next one
  int pressed = 0;
  for (int i = 0; i < 4; ++i) pressed += frame();
  EXPECT_EQ(pressed, 1);
  EXPECT_FALSE(input.pending());
}

TEST_F(ImGuiFrames, TextReplacesAFieldsContents) {
  frame();
  input.mouseMove(fieldCentre.x, fieldCentre.y);
  input.mouseButton(kMouseLeft, true);
  input.mouseButton(kMouseLeft, false);
  for (int i = 0; i < 3; ++i) frame();
  EXPECT_TRUE(ImGui::GetIO().WantTextInput);
  input.key(kKeyA, true, kModControl);  // select all
  input.key(kKeyA, false, kModControl);
  for (char c : std::string("new.obj")) input.character(static_cast<unsigned char>(c));
  input.key(kKeyEnter, true, 0);
  input.key(kKeyEnter, false, 0);
  for (int i = 0; i < 6; ++i) frame();
  EXPECT_STREQ(text, "new.obj");
  EXPECT_FALSE(ImGui::GetIO().WantTextInput);
}

}  // namespace
}  // namespace engine::ui
