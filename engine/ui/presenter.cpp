#include "engine/ui/presenter.hpp"

#include <algorithm>
#include <array>
#include <stdexcept>

#define GLFW_INCLUDE_VULKAN
#include <GLFW/glfw3.h>
#include <backends/imgui_impl_vulkan.h>
#include <imgui.h>

#include "arap/trace.hpp"
#include "engine/gpu/device_mesh.hpp"
#include "engine/render/png.hpp"

namespace engine::ui {

Presenter::Presenter(GLFWwindow* window, const PresenterOptions& options)
    : window_(window), options_(options) {}

Presenter::~Presenter() {
  if (context_) context_->device().waitIdle();
  if (imgui_) ImGui_ImplVulkan_Shutdown();
}

arap::Result<std::unique_ptr<Presenter>> Presenter::create(GLFWwindow* window,
                                                           const PresenterOptions& options) {
  if (!glfwVulkanSupported()) return arap::makeError("GLFW finds no Vulkan loader");
  std::unique_ptr<Presenter> p(new Presenter(window, options));
  gpu::ContextOptions co;
  co.validation = options.validation;
  std::uint32_t count = 0;
  const char** extensions = glfwGetRequiredInstanceExtensions(&count);
  for (std::uint32_t i = 0; i < count; ++i) co.instanceExtensions.emplace_back(extensions[i]);
  co.deviceExtensions.emplace_back(VK_KHR_SWAPCHAIN_EXTENSION_NAME);
  auto context = gpu::Context::create(co);
  if (!context) return context.error();
  p->context_ = std::move(context.value());

  VkSurfaceKHR surface = VK_NULL_HANDLE;
  if (glfwCreateWindowSurface(*p->context_->instance(), window, nullptr, &surface) != VK_SUCCESS)
    return arap::makeError("could not create a Vulkan surface for the window");
  p->surface_ = vk::raii::SurfaceKHR(p->context_->instance(), surface);
  if (!p->context_->physicalDevice().getSurfaceSupportKHR(p->context_->queueFamily(), *p->surface_))
    return arap::makeError(p->context_->deviceName() + " cannot present to this window");
  p->surfaceFormat_ = chooseSurfaceFormat(p->context_->physicalDevice(), *p->surface_);

  render::RendererOptions ro;
  ro.outputFormat = p->surfaceFormat_.format;
  ro.outputLayout = vk::ImageLayout::ePresentSrcKHR;
  ro.framesInFlight = kFramesInFlight;
  static_assert(kFramesInFlight <= gpu::kPositionBuffers,
                "a frame in flight must keep its own positions buffer");
  p->renderer_ = std::make_unique<render::Renderer>(*p->context_, ro);

  const auto& device = p->context_->device();
  p->commandPool_ = vk::raii::CommandPool(
      device, {vk::CommandPoolCreateFlagBits::eResetCommandBuffer, p->context_->queueFamily()});
  vk::raii::CommandBuffers buffers(
      device, {*p->commandPool_, vk::CommandBufferLevel::ePrimary, kFramesInFlight});
  for (auto& commands : buffers) {
    FrameSlot slot;
    slot.commands = std::move(commands);
    slot.imageAvailable = vk::raii::Semaphore(device, vk::SemaphoreCreateInfo{});
    slot.done = vk::raii::Fence(device, {vk::FenceCreateFlagBits::eSignaled});
    p->slots_.push_back(std::move(slot));
  }
  p->recreateSwapchain();
  return p;
}

void Presenter::recreateSwapchain() {
  int w = 0, h = 0;
  glfwGetFramebufferSize(window_, &w, &h);
  while ((w == 0 || h == 0) && !glfwWindowShouldClose(window_)) {
    glfwWaitEvents();
    glfwGetFramebufferSize(window_, &w, &h);
  }
  context_->device().waitIdle();
  auto next = std::make_unique<Swapchain>(*context_, *renderer_, *surface_, surfaceFormat_,
                                          vk::Extent2D{std::uint32_t(w), std::uint32_t(h)},
                                          options_.vsync, swapchain_.get());
  swapchain_ = std::move(next);
  readback_.reset();
}

void Presenter::initImGui() {
  const std::array sizes = {vk::DescriptorPoolSize{vk::DescriptorType::eCombinedImageSampler, 16}};
  imguiPool_ = vk::raii::DescriptorPool(
      context_->device(), vk::DescriptorPoolCreateInfo{
                              vk::DescriptorPoolCreateFlagBits::eFreeDescriptorSet, 16, sizes});
  ImGui_ImplVulkan_InitInfo info{};
  info.Instance = *context_->instance();
  info.PhysicalDevice = *context_->physicalDevice();
  info.Device = *context_->device();
  info.QueueFamily = context_->queueFamily();
  info.Queue = *context_->queue();
  info.DescriptorPool = *imguiPool_;
  info.MinImageCount = 2;
  info.ImageCount = std::max(2u, swapchain_->imageCount());
  info.MSAASamples = VK_SAMPLE_COUNT_1_BIT;
  ImGui_ImplVulkan_Init(&info, renderer_->finalRenderPass());
  imgui_ = true;
  context_->submitAndWait(
      [](const vk::raii::CommandBuffer& cmd) { ImGui_ImplVulkan_CreateFontsTexture(*cmd); });
  ImGui_ImplVulkan_DestroyFontUploadObjects();
}

std::optional<render::PassTimes> Presenter::waitForFrame() {
  FrameSlot& slot = slots_[slot_];
  {
    arap::trace::Scope scope("wait for the GPU", "frame");
    if (context_->device().waitForFences({*slot.done}, VK_TRUE, UINT64_MAX) != vk::Result::eSuccess)
      throw std::runtime_error("waiting for the frame fence failed");
  }
  if (!slot.submitted) return std::nullopt;
  slot.submitted = false;
  return renderer_->collectTimings(slot_);
}

arap::Result<void> Presenter::present(const render::RenderMesh& mesh,
                                      render::FrameSettings settings,
                                      const render::OverlayRecorder& overlay,
                                      const std::filesystem::path& screenshot) {
  const auto& device = context_->device();
  FrameSlot& slot = slots_[slot_];
  std::uint32_t index = 0;
  try {
    auto [result, i] = swapchain_->raii().acquireNextImage(UINT64_MAX, *slot.imageAvailable);
    index = i;
  } catch (const vk::OutOfDateKHRError&) {
    recreateSwapchain();
    return {};
  }
  device.resetFences({*slot.done});
  const vk::Extent2D extent = swapchain_->extent();
  settings.camera.width = extent.width;
  settings.camera.height = extent.height;

  const auto& cmd = slot.commands;
  cmd.reset();
  cmd.begin({vk::CommandBufferUsageFlagBits::eOneTimeSubmit});
  renderer_->record(cmd, mesh, settings, swapchain_->target(index), slot_, overlay);
  const bool shot = !screenshot.empty();
  if (shot) {
    const vk::DeviceSize bytes = vk::DeviceSize(extent.width) * extent.height * 4;
    if (!readback_)
      readback_.emplace(*context_, bytes, vk::BufferUsageFlagBits::eTransferDst,
                        gpu::MemoryIntent::Readback);
    const vk::ImageSubresourceRange range{vk::ImageAspectFlagBits::eColor, 0, 1, 0, 1};
    vk::ImageMemoryBarrier toCopy{vk::AccessFlagBits::eColorAttachmentWrite,
                                  vk::AccessFlagBits::eTransferRead,
                                  vk::ImageLayout::ePresentSrcKHR,
                                  vk::ImageLayout::eTransferSrcOptimal,
                                  VK_QUEUE_FAMILY_IGNORED,
                                  VK_QUEUE_FAMILY_IGNORED,
                                  swapchain_->image(index),
                                  range};
    cmd.pipelineBarrier(vk::PipelineStageFlagBits::eColorAttachmentOutput,
                        vk::PipelineStageFlagBits::eTransfer, {}, {}, {}, toCopy);
    const vk::BufferImageCopy region{0,         0,
                                     0,         {vk::ImageAspectFlagBits::eColor, 0, 0, 1},
                                     {0, 0, 0}, {extent.width, extent.height, 1}};
    cmd.copyImageToBuffer(swapchain_->image(index), vk::ImageLayout::eTransferSrcOptimal,
                          readback_->handle(), region);
    vk::ImageMemoryBarrier toPresent{vk::AccessFlagBits::eTransferRead,
                                     {},
                                     vk::ImageLayout::eTransferSrcOptimal,
                                     vk::ImageLayout::ePresentSrcKHR,
                                     VK_QUEUE_FAMILY_IGNORED,
                                     VK_QUEUE_FAMILY_IGNORED,
                                     swapchain_->image(index),
                                     range};
    const vk::MemoryBarrier toHost{vk::AccessFlagBits::eTransferWrite,
                                   vk::AccessFlagBits::eHostRead};
    cmd.pipelineBarrier(vk::PipelineStageFlagBits::eTransfer,
                        vk::PipelineStageFlagBits::eBottomOfPipe | vk::PipelineStageFlagBits::eHost,
                        {}, toHost, {}, toPresent);
  }
  cmd.end();

  const vk::PipelineStageFlags waitStage = vk::PipelineStageFlagBits::eColorAttachmentOutput;
  const vk::Semaphore finished = swapchain_->renderFinished(index);
  const vk::CommandBuffer raw = *cmd;
  const vk::SubmitInfo submit{*slot.imageAvailable, waitStage, raw, finished};
  bool outOfDate = false;
  {
    arap::trace::Scope scope("submit and present", "frame");
    std::lock_guard lock(context_->queueMutex());
    context_->queue().submit(submit, *slot.done);
    slot.submitted = true;
    try {
      const vk::SwapchainKHR chain = swapchain_->handle();
      const auto r = context_->queue().presentKHR({finished, chain, index});
      outOfDate = r == vk::Result::eSuboptimalKHR;
    } catch (const vk::OutOfDateKHRError&) {
      outOfDate = true;
    }
  }
  arap::Result<void> written;
  if (shot) {
    if (device.waitForFences({*slot.done}, VK_TRUE, UINT64_MAX) != vk::Result::eSuccess)
      throw std::runtime_error("waiting for the screenshot failed");
    render::RgbaImage image{extent.width, extent.height, {}};
    image.pixels.resize(std::size_t(extent.width) * extent.height * 4);
    readback_->download(*context_, image.pixels.data(), image.pixels.size());
    const bool bgra = swapchain_->format() == vk::Format::eB8G8R8A8Srgb ||
                      swapchain_->format() == vk::Format::eB8G8R8A8Unorm;
    for (std::size_t p = 0; p < image.pixels.size(); p += 4) {
      if (bgra) std::swap(image.pixels[p], image.pixels[p + 2]);
      image.pixels[p + 3] = 255;
    }
    written = render::writePng(screenshot, image);
  }
  slot_ = (slot_ + 1) % kFramesInFlight;
  if (outOfDate) recreateSwapchain();
  return written;
}

}  // namespace engine::ui
