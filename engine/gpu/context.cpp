#include "engine/gpu/context.hpp"

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <optional>
#include <set>

namespace engine::gpu {

namespace {

constexpr const char* kValidationLayer = "VK_LAYER_KHRONOS_validation";
constexpr std::uint32_t kMinApiVersion = VK_API_VERSION_1_2;

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

const char* typeName(vk::PhysicalDeviceType type) {
  switch (type) {
    case vk::PhysicalDeviceType::eDiscreteGpu:
      return "discrete GPU";
    case vk::PhysicalDeviceType::eIntegratedGpu:
      return "integrated GPU";
    case vk::PhysicalDeviceType::eVirtualGpu:
      return "virtual GPU";
    case vk::PhysicalDeviceType::eCpu:
      return "CPU";
    default:
      return "other";
  }
}

int typeRank(vk::PhysicalDeviceType type) {
  switch (type) {
    case vk::PhysicalDeviceType::eDiscreteGpu:
      return 3;
    case vk::PhysicalDeviceType::eIntegratedGpu:
      return 2;
    case vk::PhysicalDeviceType::eVirtualGpu:
      return 1;
    default:
      return 0;
  }
}

// The messenger's user data: a counter owned by Context::Impl, which outlives the messenger.
VKAPI_ATTR VkBool32 VKAPI_CALL onValidationMessage(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                   VkDebugUtilsMessageTypeFlagsEXT /*types*/,
                                                   const VkDebugUtilsMessengerCallbackDataEXT* data,
                                                   void* userData) {
  auto* counter = static_cast<std::atomic<std::uint32_t>*>(userData);
  if (severity >= VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT) counter->fetch_add(1);
  const char* level =
      severity >= VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT ? "error" : "warning";
  std::fprintf(stderr, "vulkan validation %s: %s\n", level,
               data && data->pMessage ? data->pMessage : "(no message)");
  return VK_FALSE;
}

vk::DebugUtilsMessengerCreateInfoEXT messengerInfo(std::atomic<std::uint32_t>* counter) {
  using Severity = vk::DebugUtilsMessageSeverityFlagBitsEXT;
  using Type = vk::DebugUtilsMessageTypeFlagBitsEXT;
  return vk::DebugUtilsMessengerCreateInfoEXT{
      {},
      Severity::eWarning | Severity::eError,
      Type::eGeneral | Type::eValidation | Type::ePerformance,
      &onValidationMessage,
      counter};
}

bool hasLayer(const vk::raii::Context& loader, const char* name) {
  for (const auto& layer : loader.enumerateInstanceLayerProperties())
    if (std::string_view(layer.layerName.data()) == name) return true;
  return false;
}

bool hasDeviceExtensions(const vk::raii::PhysicalDevice& device,
                         const std::vector<std::string>& wanted) {
  auto available = device.enumerateDeviceExtensionProperties();
  for (const auto& name : wanted) {
    bool found = std::any_of(available.begin(), available.end(), [&](const auto& e) {
      return name == std::string_view(e.extensionName.data());
    });
    if (!found) return false;
  }
  return true;
}

std::optional<std::uint32_t> pickQueueFamily(const vk::raii::PhysicalDevice& device,
                                             const ContextOptions& options) {
  auto families = device.getQueueFamilyProperties();
  const auto wanted = vk::QueueFlagBits::eGraphics | vk::QueueFlagBits::eCompute;
  for (std::uint32_t i = 0; i < families.size(); ++i) {
    if ((families[i].queueFlags & wanted) != wanted) continue;
    if (options.queueFilter && !options.queueFilter(device, i)) continue;
    return i;
  }
  return std::nullopt;
}

// Logs the chosen device once per process and device name, not once per context.
void logChoice(const std::string& name, vk::PhysicalDeviceType type) {
  static std::mutex mutex;
  static std::set<std::string> logged;
  std::lock_guard lock(mutex);
  if (logged.insert(name).second && std::getenv("ARAP_VERBOSE"))  // else a failure has 2 lines
    std::fprintf(stderr, "vulkan: using %s (%s)\n", name.c_str(), typeName(type));
}

}  // namespace

struct Context::Impl {
  // Members in creation order; they are destroyed in reverse, device objects before the device
  // and the messenger before the instance.
  std::atomic<std::uint32_t> validationMessages{0};
  vk::raii::Context loader;
  vk::raii::Instance instance = nullptr;
  vk::raii::DebugUtilsMessengerEXT messenger = nullptr;
  vk::raii::PhysicalDevice physicalDevice = nullptr;
  vk::raii::Device device = nullptr;
  vk::raii::Queue queue = nullptr;
  vk::raii::CommandPool commandPool = nullptr;  // for submitAndWait, guarded by queueMutex
  std::uint32_t queueFamily = 0;
  vk::PhysicalDeviceProperties properties;
  vk::PhysicalDeviceFeatures enabledFeatures;
  mutable std::mutex queueMutex;
};

namespace {

arap::Error noDevice(const std::string& why) {
  return arap::makeError("no Vulkan device found (" + why + ")");
}

// Picks by name substring (case-insensitive), else by type: discrete > integrated > other.
arap::Result<vk::raii::PhysicalDevice> choosePhysicalDevice(const vk::raii::Instance& instance,
                                                            const ContextOptions& options) {
  vk::raii::PhysicalDevices devices(instance);
  if (devices.empty()) return noDevice("the Vulkan loader lists no physical device");

  std::string wantedName = options.deviceName;
  if (wantedName.empty()) {
    if (const char* env = std::getenv("ARAP_VULKAN_DEVICE")) wantedName = env;
  }

  std::string names;
  int bestRank = -1;
  std::size_t best = devices.size();
  for (std::size_t i = 0; i < devices.size(); ++i) {
    auto props = devices[i].getProperties();
    std::string name = props.deviceName.data();
    names += (names.empty() ? "" : ", ") + name;
    if (props.apiVersion < kMinApiVersion) continue;
    if (!pickQueueFamily(devices[i], options)) continue;
    if (!hasDeviceExtensions(devices[i], options.deviceExtensions)) continue;
    if (!wantedName.empty()) {
      if (lower(name).find(lower(wantedName)) == std::string::npos) continue;
      best = i;
      break;
    }
    if (typeRank(props.deviceType) > bestRank) {
      bestRank = typeRank(props.deviceType);
      best = i;
    }
  }
  if (best == devices.size()) {
    if (!wantedName.empty())
      return noDevice("none named like '" + wantedName + "' is usable; devices: " + names);
    return noDevice("none of [" + names +
                    "] offers Vulkan 1.2, a graphics+compute queue and the required extensions");
  }
  return std::move(devices[best]);
}

vk::PhysicalDeviceFeatures optionalFeatures(const vk::PhysicalDeviceFeatures& supported) {
  // Only what the renderer may use and most devices have; absent ones stay off.
  vk::PhysicalDeviceFeatures f;
  f.fillModeNonSolid = supported.fillModeNonSolid;
  f.samplerAnisotropy = supported.samplerAnisotropy;
  f.wideLines = supported.wideLines;
  f.largePoints = supported.largePoints;
  return f;
}

}  // namespace

arap::Result<std::unique_ptr<Context>> Context::create(const ContextOptions& options) {
  auto impl = std::make_unique<Impl>();
  try {
    impl->loader = vk::raii::Context();
  } catch (const std::exception& e) {
    return noDevice(std::string("cannot load the Vulkan loader: ") + e.what());
  }

  try {
    std::vector<const char*> layers;
    std::vector<const char*> extensions;
    for (const auto& e : options.instanceExtensions) extensions.push_back(e.c_str());
    if (options.validation) {
      if (!hasLayer(impl->loader, kValidationLayer))
        return arap::makeError(std::string("validation requested but ") + kValidationLayer +
                               " is not installed");
      layers.push_back(kValidationLayer);
      extensions.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
    }

    vk::ApplicationInfo app("arap", 1, "arap-engine", 1, VK_API_VERSION_1_3);
    vk::InstanceCreateInfo instanceInfo({}, &app, layers, extensions);
    // Chained so that instance creation and destruction are checked too.
    auto earlyMessenger = messengerInfo(&impl->validationMessages);
    if (options.validation) instanceInfo.pNext = &earlyMessenger;
    impl->instance = vk::raii::Instance(impl->loader, instanceInfo);
    if (options.validation)
      impl->messenger = vk::raii::DebugUtilsMessengerEXT(impl->instance,
                                                         messengerInfo(&impl->validationMessages));

    auto chosen = choosePhysicalDevice(impl->instance, options);
    if (!chosen) return chosen.error();
    impl->physicalDevice = std::move(chosen.value());
    impl->properties = impl->physicalDevice.getProperties();
    impl->queueFamily = *pickQueueFamily(impl->physicalDevice, options);

    float priority = 1.0f;
    vk::DeviceQueueCreateInfo queueInfo({}, impl->queueFamily, 1, &priority);
    std::vector<const char*> deviceExtensions;
    for (const auto& e : options.deviceExtensions) deviceExtensions.push_back(e.c_str());
    impl->enabledFeatures = optionalFeatures(impl->physicalDevice.getFeatures());
    vk::DeviceCreateInfo deviceInfo({}, queueInfo, {}, deviceExtensions, &impl->enabledFeatures);
    impl->device = vk::raii::Device(impl->physicalDevice, deviceInfo);
    impl->queue = vk::raii::Queue(impl->device, impl->queueFamily, 0);
    impl->commandPool = vk::raii::CommandPool(
        impl->device,
        vk::CommandPoolCreateInfo(vk::CommandPoolCreateFlagBits::eTransient |
                                      vk::CommandPoolCreateFlagBits::eResetCommandBuffer,
                                  impl->queueFamily));
  } catch (const vk::SystemError& e) {
    return noDevice(e.what());
  }

  logChoice(impl->properties.deviceName.data(), impl->properties.deviceType);
  return std::unique_ptr<Context>(new Context(std::move(impl)));
}

Context::Context(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

Context::~Context() {
  if (impl_ && *impl_->device) impl_->device.waitIdle();
}

const vk::raii::Context& Context::loader() const {
  return impl_->loader;
}
const vk::raii::Instance& Context::instance() const {
  return impl_->instance;
}
const vk::raii::PhysicalDevice& Context::physicalDevice() const {
  return impl_->physicalDevice;
}
const vk::raii::Device& Context::device() const {
  return impl_->device;
}
const vk::raii::Queue& Context::queue() const {
  return impl_->queue;
}
std::uint32_t Context::queueFamily() const {
  return impl_->queueFamily;
}
std::string Context::deviceName() const {
  return impl_->properties.deviceName.data();
}
bool Context::isDiscrete() const {
  return impl_->properties.deviceType == vk::PhysicalDeviceType::eDiscreteGpu;
}
double Context::timestampPeriod() const {
  return impl_->properties.limits.timestampPeriod;
}
const vk::PhysicalDeviceProperties& Context::properties() const {
  return impl_->properties;
}
const vk::PhysicalDeviceFeatures& Context::enabledFeatures() const {
  return impl_->enabledFeatures;
}
std::mutex& Context::queueMutex() const {
  return impl_->queueMutex;
}

std::uint32_t Context::validationMessages() const {
  return impl_->validationMessages.load();
}

void Context::submitAndWait(
    const std::function<void(const vk::raii::CommandBuffer&)>& record) const {
  std::lock_guard lock(impl_->queueMutex);
  vk::raii::CommandBuffers buffers(
      impl_->device,
      vk::CommandBufferAllocateInfo(*impl_->commandPool, vk::CommandBufferLevel::ePrimary, 1));
  const vk::raii::CommandBuffer& cmd = buffers.front();
  cmd.begin(vk::CommandBufferBeginInfo(vk::CommandBufferUsageFlagBits::eOneTimeSubmit));
  record(cmd);
  cmd.end();
  vk::raii::Fence fence(impl_->device, vk::FenceCreateInfo());
  vk::CommandBuffer raw = *cmd;
  impl_->queue.submit(vk::SubmitInfo({}, {}, raw), *fence);
  if (impl_->device.waitForFences(*fence, VK_TRUE, UINT64_MAX) != vk::Result::eSuccess)
    throw std::runtime_error("submitAndWait: waiting for the fence failed");
}

void Context::submit(vk::CommandBuffer commandBuffer, vk::Fence fence) const {
  std::lock_guard lock(impl_->queueMutex);
  impl_->queue.submit(vk::SubmitInfo({}, {}, commandBuffer), fence);
}

std::vector<std::string> listDevices() {
  std::vector<std::string> names;
  try {
    vk::raii::Context loader;
    vk::ApplicationInfo app("arap", 1, "arap-engine", 1, VK_API_VERSION_1_2);
    vk::raii::Instance instance(loader, vk::InstanceCreateInfo({}, &app));
    vk::raii::PhysicalDevices devices(instance);
    for (const auto& d : devices) names.emplace_back(d.getProperties().deviceName.data());
  } catch (const std::exception&) {
    names.clear();  // no loader or no driver: nothing to list
  }
  return names;
}

}  // namespace engine::gpu
