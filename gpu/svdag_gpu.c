/* Vulkan context, buffers and the compute dispatches of svdag_gpu.h. */
#include "svdag_gpu.h"

#include <dirent.h>
#include <stddef.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <vulkan/vulkan.h>

#include "svdag_decode.h"
#include "spirv/svdag_decode_comp.h"
#include "spirv/svdag_query_comp.h"
#include "spirv/svdag_render_comp.h"

enum {
    PIPELINE_QUERY,
    PIPELINE_DECODE,
    PIPELINE_RENDER,
    PIPELINE_COUNT
};
enum {
    LOCAL_SIZE = 64,
    RENDER_TILE = 8,
    PUSH_CONSTANT_BYTES = 128
};

struct svdag_gpu {
    VkInstance instance;
    VkDebugUtilsMessengerEXT messenger;
    VkPhysicalDevice physical;
    VkDevice device;
    VkQueue queue;
    uint32_t queue_family;
    VkCommandPool pool;
    VkCommandBuffer cmd;
    VkFence fence;
    VkPipelineLayout layout;
    VkPipeline pipelines[PIPELINE_COUNT];
    VkPhysicalDeviceMemoryProperties memory;
    uint64_t max_allocation;
    uint32_t max_groups_x;
    uint32_t validation_count;
    char device_name[VK_MAX_PHYSICAL_DEVICE_NAME_SIZE];
    char message[512];
};

struct svdag_gpu_buffer {
    svdag_gpu *gpu;
    VkBuffer buffer;
    VkDeviceMemory memory;
    void *mapped;
    uint64_t size;
    uint64_t address;
};

static svdag_result fail(svdag_gpu *gpu, svdag_result s, const char *format, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
static svdag_result fail(svdag_gpu *gpu, svdag_result s, const char *format, ...) {
    va_list ap;
    va_start(ap, format);
    vsnprintf(gpu->message, sizeof gpu->message, format, ap);
    va_end(ap);
    return s;
}

static VKAPI_ATTR VkBool32 VKAPI_CALL
on_validation(VkDebugUtilsMessageSeverityFlagBitsEXT severity, VkDebugUtilsMessageTypeFlagsEXT type,
              const VkDebugUtilsMessengerCallbackDataEXT *data, void *user) {
    (void)type;
    svdag_gpu *gpu = user;
    if (severity >= VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT) {
        gpu->validation_count++;
        fprintf(stderr, "svdag gpu: validation %s: %s\n",
                severity >= VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT ? "error" : "warning",
                data->pMessage ? data->pMessage : "(no message)");
    }
    return VK_FALSE;
}

static double now_seconds(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* The lavapipe ICD manifest in the usual places, or NULL. */
static int find_lavapipe_icd(char *out, size_t out_size) {
    static const char *const dirs[] = {"/usr/share/vulkan/icd.d", "/usr/local/share/vulkan/icd.d",
                                       "/etc/vulkan/icd.d"};
    for (size_t i = 0; i < sizeof dirs / sizeof *dirs; i++) {
        DIR *d = opendir(dirs[i]);
        if (!d) continue;
        struct dirent *e;
        int found = 0;
        while (!found && (e = readdir(d)))
            if (strncmp(e->d_name, "lvp_icd", 7) == 0 && strstr(e->d_name, ".json")) {
                snprintf(out, out_size, "%s/%s", dirs[i], e->d_name);
                found = 1;
            }
        closedir(d);
        if (found) return 1;
    }
    return 0;
}

static int layer_present(const char *name) {
    uint32_t n = 0;
    if (vkEnumerateInstanceLayerProperties(&n, NULL) != VK_SUCCESS || n == 0) return 0;
    VkLayerProperties *props = calloc(n, sizeof *props);
    if (!props) return 0;
    int found = 0;
    if (vkEnumerateInstanceLayerProperties(&n, props) == VK_SUCCESS)
        for (uint32_t i = 0; i < n; i++)
            if (strcmp(props[i].layerName, name) == 0) found = 1;
    free(props);
    return found;
}

static int is_lavapipe(const VkPhysicalDeviceProperties *p) {
    return p->deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU &&
           strstr(p->deviceName, "llvmpipe") != NULL;
}

static int device_rank(const VkPhysicalDeviceProperties *p) {
    switch (p->deviceType) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return 4;
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return 3;
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return 2;
    case VK_PHYSICAL_DEVICE_TYPE_CPU: return 1;
    default: return 0;
    }
}

static svdag_result make_pipeline(svdag_gpu *gpu, const uint32_t *code, size_t bytes,
                                  VkPipeline *out) {
    VkShaderModuleCreateInfo mi = {.sType = VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
    mi.codeSize = bytes;
    mi.pCode = code;
    VkShaderModule module;
    VkResult vr = vkCreateShaderModule(gpu->device, &mi, NULL, &module);
    if (vr != VK_SUCCESS)
        return fail(gpu, SVDAG_GPU_ERR_VULKAN, "vkCreateShaderModule: %d", (int)vr);
    VkComputePipelineCreateInfo ci = {.sType = VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
    ci.stage.sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO;
    ci.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
    ci.stage.module = module;
    ci.stage.pName = "main";
    ci.layout = gpu->layout;
    vr = vkCreateComputePipelines(gpu->device, VK_NULL_HANDLE, 1, &ci, NULL, out);
    vkDestroyShaderModule(gpu->device, module, NULL);
    if (vr != VK_SUCCESS)
        return fail(gpu, SVDAG_GPU_ERR_VULKAN, "vkCreateComputePipelines: %d", (int)vr);
    return SVDAG_OK;
}

static svdag_result create_checked(svdag_gpu *gpu, const svdag_gpu_options *o) {
    char icd[1024];
    if (o->device == SVDAG_GPU_DEVICE_LAVAPIPE && !getenv("VK_DRIVER_FILES")) {
        if (!find_lavapipe_icd(icd, sizeof icd))
            return fail(gpu, SVDAG_GPU_ERR_NO_DEVICE,
                        "no lavapipe driver found (lvp_icd*.json in /usr/share/vulkan/icd.d; "
                        "Debian package mesa-vulkan-drivers)");
        /* ENVIRONMENT.md: pin the loader, or a machine with a GPU picks that. */
        setenv("VK_DRIVER_FILES", icd, 1);
        setenv("VK_ICD_FILENAMES", icd, 1);
    }
    const char *layer = "VK_LAYER_KHRONOS_validation";
    if (o->validation && !layer_present(layer))
        return fail(gpu, SVDAG_GPU_ERR_NO_LAYER,
                    "--validation: %s is not installed (Debian package vulkan-validationlayers)",
                    layer);
    VkApplicationInfo app = {.sType = VK_STRUCTURE_TYPE_APPLICATION_INFO};
    app.pApplicationName = "svdag";
    app.apiVersion = VK_API_VERSION_1_2;
    VkInstanceCreateInfo ii = {.sType = VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
    ii.pApplicationInfo = &app;
    const char *extensions[] = {VK_EXT_DEBUG_UTILS_EXTENSION_NAME};
    VkDebugUtilsMessengerCreateInfoEXT mi = {
        .sType = VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
    mi.messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT |
                         VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
    mi.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT |
                     VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT;
    mi.pfnUserCallback = on_validation;
    mi.pUserData = gpu;
    if (o->validation) {
        ii.enabledLayerCount = 1;
        ii.ppEnabledLayerNames = &layer;
        ii.enabledExtensionCount = 1;
        ii.ppEnabledExtensionNames = extensions;
        ii.pNext = &mi; /* also covers instance creation and destruction */
    }
    VkResult vr = vkCreateInstance(&ii, NULL, &gpu->instance);
    const char *drivers = getenv("VK_DRIVER_FILES");
    if (vr == VK_ERROR_INCOMPATIBLE_DRIVER || vr == VK_ERROR_INITIALIZATION_FAILED)
        return fail(gpu, SVDAG_GPU_ERR_NO_DEVICE,
                    "no Vulkan driver could be loaded (VK_DRIVER_FILES=%s)",
                    drivers ? drivers : "(unset)");
    if (vr != VK_SUCCESS) return fail(gpu, SVDAG_GPU_ERR_VULKAN, "vkCreateInstance: %d", (int)vr);
    if (o->validation) {
        PFN_vkCreateDebugUtilsMessengerEXT create =
            (PFN_vkCreateDebugUtilsMessengerEXT)vkGetInstanceProcAddr(
                gpu->instance, "vkCreateDebugUtilsMessengerEXT");
        if (create) create(gpu->instance, &mi, NULL, &gpu->messenger);
    }
    uint32_t n = 0;
    vkEnumeratePhysicalDevices(gpu->instance, &n, NULL);
    if (n == 0)
        return fail(gpu, SVDAG_GPU_ERR_NO_DEVICE, "no Vulkan device found (VK_DRIVER_FILES=%s)",
                    drivers ? drivers : "(unset)");
    VkPhysicalDevice *devices = calloc(n, sizeof *devices);
    if (!devices) return fail(gpu, SVDAG_ERR_OUT_OF_MEMORY, "no memory");
    vkEnumeratePhysicalDevices(gpu->instance, &n, devices);
    int best = -1, best_rank = -1;
    for (uint32_t i = 0; i < n; i++) {
        VkPhysicalDeviceProperties p;
        vkGetPhysicalDeviceProperties(devices[i], &p);
        int rank =
            o->device == SVDAG_GPU_DEVICE_LAVAPIPE ? (is_lavapipe(&p) ? 1 : -1) : device_rank(&p);
        if (rank > best_rank) {
            best = (int)i;
            best_rank = rank;
        }
    }
    if (best < 0) {
        free(devices);
        return fail(gpu, SVDAG_GPU_ERR_NO_DEVICE,
                    "no lavapipe (llvmpipe) device among the %u found", n);
    }
    gpu->physical = devices[best];
    free(devices);
    VkPhysicalDeviceProperties props;
    vkGetPhysicalDeviceProperties(gpu->physical, &props);
    snprintf(gpu->device_name, sizeof gpu->device_name, "%s", props.deviceName);
    gpu->max_groups_x = props.limits.maxComputeWorkGroupCount[0];
    VkPhysicalDeviceMaintenance3Properties m3 = {
        .sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MAINTENANCE_3_PROPERTIES};
    VkPhysicalDeviceProperties2 p2 = {.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2};
    p2.pNext = &m3;
    vkGetPhysicalDeviceProperties2(gpu->physical, &p2);
    gpu->max_allocation = m3.maxMemoryAllocationSize;
    if (props.apiVersion < VK_API_VERSION_1_2)
        return fail(gpu, SVDAG_GPU_ERR_NO_FEATURE, "%s supports Vulkan %u.%u; 1.2 is needed",
                    gpu->device_name, VK_API_VERSION_MAJOR(props.apiVersion),
                    VK_API_VERSION_MINOR(props.apiVersion));
    VkPhysicalDeviceVulkan12Features f12 = {
        .sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES};
    VkPhysicalDeviceFeatures2 f2 = {.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2};
    f2.pNext = &f12;
    vkGetPhysicalDeviceFeatures2(gpu->physical, &f2);
    if (!f2.features.shaderInt64 || !f12.bufferDeviceAddress)
        return fail(gpu, SVDAG_GPU_ERR_NO_FEATURE, "%s lacks %s", gpu->device_name,
                    !f2.features.shaderInt64 ? "shaderInt64" : "bufferDeviceAddress");
    uint32_t qn = 0;
    vkGetPhysicalDeviceQueueFamilyProperties(gpu->physical, &qn, NULL);
    VkQueueFamilyProperties *qp = calloc(qn ? qn : 1, sizeof *qp);
    if (!qp) return fail(gpu, SVDAG_ERR_OUT_OF_MEMORY, "no memory");
    vkGetPhysicalDeviceQueueFamilyProperties(gpu->physical, &qn, qp);
    gpu->queue_family = UINT32_MAX;
    for (uint32_t i = 0; i < qn && gpu->queue_family == UINT32_MAX; i++)
        if (qp[i].queueFlags & VK_QUEUE_COMPUTE_BIT) gpu->queue_family = i;
    free(qp);
    if (gpu->queue_family == UINT32_MAX)
        return fail(gpu, SVDAG_GPU_ERR_NO_FEATURE, "%s has no compute queue", gpu->device_name);
    float priority = 1.0f;
    VkDeviceQueueCreateInfo qi = {.sType = VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
    qi.queueFamilyIndex = gpu->queue_family;
    qi.queueCount = 1;
    qi.pQueuePriorities = &priority;
    /* Enable exactly what the shaders use. */
    VkPhysicalDeviceVulkan12Features e12 = {
        .sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES};
    e12.bufferDeviceAddress = VK_TRUE;
    VkPhysicalDeviceFeatures2 e2 = {.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2};
    e2.pNext = &e12;
    e2.features.shaderInt64 = VK_TRUE;
    VkDeviceCreateInfo di = {.sType = VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO};
    di.pNext = &e2;
    di.queueCreateInfoCount = 1;
    di.pQueueCreateInfos = &qi;
    vr = vkCreateDevice(gpu->physical, &di, NULL, &gpu->device);
    if (vr != VK_SUCCESS) return fail(gpu, SVDAG_GPU_ERR_VULKAN, "vkCreateDevice: %d", (int)vr);
    vkGetDeviceQueue(gpu->device, gpu->queue_family, 0, &gpu->queue);
    vkGetPhysicalDeviceMemoryProperties(gpu->physical, &gpu->memory);
    VkCommandPoolCreateInfo pi = {.sType = VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
    pi.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
    pi.queueFamilyIndex = gpu->queue_family;
    if ((vr = vkCreateCommandPool(gpu->device, &pi, NULL, &gpu->pool)) != VK_SUCCESS)
        return fail(gpu, SVDAG_GPU_ERR_VULKAN, "vkCreateCommandPool: %d", (int)vr);
    VkCommandBufferAllocateInfo ai = {.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
    ai.commandPool = gpu->pool;
    ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    ai.commandBufferCount = 1;
    if ((vr = vkAllocateCommandBuffers(gpu->device, &ai, &gpu->cmd)) != VK_SUCCESS)
        return fail(gpu, SVDAG_GPU_ERR_VULKAN, "vkAllocateCommandBuffers: %d", (int)vr);
    VkFenceCreateInfo fi = {.sType = VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
    if ((vr = vkCreateFence(gpu->device, &fi, NULL, &gpu->fence)) != VK_SUCCESS)
        return fail(gpu, SVDAG_GPU_ERR_VULKAN, "vkCreateFence: %d", (int)vr);
    VkPushConstantRange range = {VK_SHADER_STAGE_COMPUTE_BIT, 0, PUSH_CONSTANT_BYTES};
    VkPipelineLayoutCreateInfo li = {.sType = VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
    li.pushConstantRangeCount = 1;
    li.pPushConstantRanges = &range;
    if ((vr = vkCreatePipelineLayout(gpu->device, &li, NULL, &gpu->layout)) != VK_SUCCESS)
        return fail(gpu, SVDAG_GPU_ERR_VULKAN, "vkCreatePipelineLayout: %d", (int)vr);
    return SVDAG_OK;
}

/* Pipelines are compiled on first use: lavapipe spends a few hundred
 * milliseconds on each, and most runs need one. */
static svdag_result pipeline(svdag_gpu *gpu, int which) {
    if (gpu->pipelines[which]) return SVDAG_OK;
    switch (which) {
    case PIPELINE_QUERY:
        return make_pipeline(gpu, svdag_query_comp, sizeof svdag_query_comp,
                             &gpu->pipelines[which]);
    case PIPELINE_DECODE:
        return make_pipeline(gpu, svdag_decode_comp, sizeof svdag_decode_comp,
                             &gpu->pipelines[which]);
    default:
        return make_pipeline(gpu, svdag_render_comp, sizeof svdag_render_comp,
                             &gpu->pipelines[which]);
    }
}

/* The caller's options sized by its header (svdag_gpu.h), copied into *out,
 * which holds every default when user is NULL. */
static svdag_result options_in(const svdag_gpu_options *user, svdag_gpu_options *out) {
    /* Options 1.0 are the whole struct of this header. */
    return svdag_options_copy_in(user, sizeof *out, sizeof *out, out);
}

svdag_result svdag_gpu_create(const svdag_gpu_options *options, svdag_gpu **out_gpu, char *message,
                              size_t message_size) {
    *out_gpu = NULL;
    svdag_gpu_options checked;
    svdag_result valid = options_in(options, &checked);
    if (valid != SVDAG_OK) {
        if (message && message_size)
            snprintf(message, message_size, "%s",
                     valid == SVDAG_ERR_INVALID_ARGUMENT
                         ? "svdag_gpu_options.struct_size not set (svdag_gpu_options_init)"
                         : "svdag_gpu_options of a later version set options this runner lacks");
        return valid;
    }
    svdag_gpu *gpu = calloc(1, sizeof *gpu);
    if (!gpu) {
        if (message && message_size) snprintf(message, message_size, "no memory");
        return SVDAG_ERR_OUT_OF_MEMORY;
    }
    svdag_result s = create_checked(gpu, &checked);
    if (s) {
        if (message && message_size) snprintf(message, message_size, "%s", gpu->message);
        svdag_gpu_destroy(gpu);
        return s;
    }
    *out_gpu = gpu;
    return SVDAG_OK;
}

void svdag_gpu_destroy(svdag_gpu *gpu) {
    if (!gpu) return;
    if (gpu->device) {
        vkDeviceWaitIdle(gpu->device);
        for (int i = 0; i < PIPELINE_COUNT; i++)
            if (gpu->pipelines[i]) vkDestroyPipeline(gpu->device, gpu->pipelines[i], NULL);
        if (gpu->layout) vkDestroyPipelineLayout(gpu->device, gpu->layout, NULL);
        if (gpu->fence) vkDestroyFence(gpu->device, gpu->fence, NULL);
        if (gpu->pool) vkDestroyCommandPool(gpu->device, gpu->pool, NULL);
        vkDestroyDevice(gpu->device, NULL);
    }
    if (gpu->instance) {
        if (gpu->messenger) {
            PFN_vkDestroyDebugUtilsMessengerEXT destroy =
                (PFN_vkDestroyDebugUtilsMessengerEXT)vkGetInstanceProcAddr(
                    gpu->instance, "vkDestroyDebugUtilsMessengerEXT");
            if (destroy) destroy(gpu->instance, gpu->messenger, NULL);
        }
        vkDestroyInstance(gpu->instance, NULL);
    }
    free(gpu);
}

const char *svdag_gpu_device_name(const svdag_gpu *gpu) { return gpu->device_name; }
const char *svdag_gpu_message(const svdag_gpu *gpu) { return gpu->message; }
uint32_t svdag_gpu_validation_count(const svdag_gpu *gpu) { return gpu->validation_count; }

/* ---- buffers ---------------------------------------------------------- */

static int memory_type(const svdag_gpu *gpu, uint32_t bits, VkMemoryPropertyFlags want) {
    for (uint32_t i = 0; i < gpu->memory.memoryTypeCount; i++)
        if ((bits >> i & 1u) && (gpu->memory.memoryTypes[i].propertyFlags & want) == want)
            return (int)i;
    return -1;
}

svdag_result svdag_gpu_buffer_create(svdag_gpu *gpu, uint64_t size, svdag_gpu_buffer **out) {
    *out = NULL;
    if (size == 0) size = 4;
    size = (size + 3u) & ~(uint64_t)3u;
    if (gpu->max_allocation && size > gpu->max_allocation)
        return fail(gpu, SVDAG_GPU_ERR_TOO_LARGE,
                    "a buffer of %llu bytes exceeds the device's %llu-byte allocation limit",
                    (unsigned long long)size, (unsigned long long)gpu->max_allocation);
    svdag_gpu_buffer *b = calloc(1, sizeof *b);
    if (!b) return fail(gpu, SVDAG_ERR_OUT_OF_MEMORY, "no memory");
    b->gpu = gpu;
    b->size = size;
    VkBufferCreateInfo bi = {.sType = VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
    bi.size = size;
    bi.usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_SHADER_DEVICE_ADDRESS_BIT |
               VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;
    bi.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
    VkResult vr = vkCreateBuffer(gpu->device, &bi, NULL, &b->buffer);
    if (vr != VK_SUCCESS) {
        free(b);
        return fail(gpu,
                    vr == VK_ERROR_OUT_OF_HOST_MEMORY || vr == VK_ERROR_OUT_OF_DEVICE_MEMORY
                        ? SVDAG_ERR_OUT_OF_MEMORY
                        : SVDAG_GPU_ERR_VULKAN,
                    "vkCreateBuffer(%llu bytes): %d", (unsigned long long)size, (int)vr);
    }
    VkMemoryRequirements req;
    vkGetBufferMemoryRequirements(gpu->device, b->buffer, &req);
    /* Host-visible memory that the device reads directly: on lavapipe and
     * integrated GPUs that is all memory; on a discrete GPU it is read over
     * the bus, which is correct if slower than a staged copy. */
    int type =
        memory_type(gpu, req.memoryTypeBits,
                    VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT |
                        VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
    if (type < 0)
        type =
            memory_type(gpu, req.memoryTypeBits,
                        VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT);
    if (type < 0) {
        svdag_gpu_buffer_destroy(b);
        return fail(gpu, SVDAG_GPU_ERR_NO_FEATURE, "no host-visible coherent memory type");
    }
    VkMemoryAllocateFlagsInfo flags = {.sType = VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_FLAGS_INFO};
    flags.flags = VK_MEMORY_ALLOCATE_DEVICE_ADDRESS_BIT;
    VkMemoryAllocateInfo mi = {.sType = VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
    mi.pNext = &flags;
    mi.allocationSize = req.size;
    mi.memoryTypeIndex = (uint32_t)type;
    vr = vkAllocateMemory(gpu->device, &mi, NULL, &b->memory);
    if (vr != VK_SUCCESS) {
        svdag_gpu_buffer_destroy(b);
        return fail(gpu, SVDAG_ERR_OUT_OF_MEMORY, "vkAllocateMemory(%llu bytes): %d",
                    (unsigned long long)req.size, (int)vr);
    }
    if ((vr = vkBindBufferMemory(gpu->device, b->buffer, b->memory, 0)) != VK_SUCCESS ||
        (vr = vkMapMemory(gpu->device, b->memory, 0, VK_WHOLE_SIZE, 0, &b->mapped)) != VK_SUCCESS) {
        svdag_gpu_buffer_destroy(b);
        return fail(gpu, SVDAG_GPU_ERR_VULKAN, "binding or mapping a buffer: %d", (int)vr);
    }
    VkBufferDeviceAddressInfo ai = {.sType = VK_STRUCTURE_TYPE_BUFFER_DEVICE_ADDRESS_INFO};
    ai.buffer = b->buffer;
    b->address = vkGetBufferDeviceAddress(gpu->device, &ai);
    *out = b;
    return SVDAG_OK;
}

void *svdag_gpu_buffer_map(svdag_gpu_buffer *b) { return b->mapped; }
uint64_t svdag_gpu_buffer_address(const svdag_gpu_buffer *b) { return b->address; }
uint64_t svdag_gpu_buffer_size(const svdag_gpu_buffer *b) { return b->size; }

void svdag_gpu_buffer_destroy(svdag_gpu_buffer *b) {
    if (!b) return;
    if (b->mapped) vkUnmapMemory(b->gpu->device, b->memory);
    if (b->buffer) vkDestroyBuffer(b->gpu->device, b->buffer, NULL);
    if (b->memory) vkFreeMemory(b->gpu->device, b->memory, NULL);
    free(b);
}

svdag_result svdag_gpu_upload(svdag_gpu *gpu, const void *data, uint64_t size,
                              svdag_gpu_buffer **out) {
    svdag_result s = svdag_gpu_buffer_create(gpu, size, out);
    if (s) return s;
    memcpy((*out)->mapped, data, (size_t)size);
    return SVDAG_OK;
}

/* ---- dispatch --------------------------------------------------------- */

/* Records and runs one dispatch (x groups by y) of a pipeline and waits
 * for it; the barrier makes the shader's writes visible to the mapped
 * memory. */
static svdag_result dispatch_pipeline(svdag_gpu *gpu, VkPipeline pipe, const void *push,
                                      uint32_t push_size, uint32_t groups_x, uint32_t groups_y,
                                      double *seconds) {
    VkCommandBufferBeginInfo bi = {.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
    bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    vkResetCommandBuffer(gpu->cmd, 0);
    VkResult vr = vkBeginCommandBuffer(gpu->cmd, &bi);
    if (vr != VK_SUCCESS)
        return fail(gpu, SVDAG_GPU_ERR_VULKAN, "vkBeginCommandBuffer: %d", (int)vr);
    vkCmdBindPipeline(gpu->cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipe);
    vkCmdPushConstants(gpu->cmd, gpu->layout, VK_SHADER_STAGE_COMPUTE_BIT, 0, push_size, push);
    vkCmdDispatch(gpu->cmd, groups_x, groups_y, 1);
    VkMemoryBarrier mb = {.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER};
    mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
    mb.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
    vkCmdPipelineBarrier(gpu->cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_PIPELINE_STAGE_HOST_BIT,
                         0, 1, &mb, 0, NULL, 0, NULL);
    if ((vr = vkEndCommandBuffer(gpu->cmd)) != VK_SUCCESS)
        return fail(gpu, SVDAG_GPU_ERR_VULKAN, "vkEndCommandBuffer: %d", (int)vr);
    VkSubmitInfo si = {.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO};
    si.commandBufferCount = 1;
    si.pCommandBuffers = &gpu->cmd;
    vkResetFences(gpu->device, 1, &gpu->fence);
    double t0 = now_seconds();
    if ((vr = vkQueueSubmit(gpu->queue, 1, &si, gpu->fence)) != VK_SUCCESS)
        return fail(gpu, SVDAG_GPU_ERR_VULKAN, "vkQueueSubmit: %d", (int)vr);
    if ((vr = vkWaitForFences(gpu->device, 1, &gpu->fence, VK_TRUE, UINT64_MAX)) != VK_SUCCESS)
        return fail(gpu, SVDAG_GPU_ERR_VULKAN, "vkWaitForFences: %d", (int)vr);
    if (seconds) *seconds += now_seconds() - t0;
    return SVDAG_OK;
}

static svdag_result dispatch(svdag_gpu *gpu, int which, const void *push, uint32_t push_size,
                             uint32_t groups_x, uint32_t groups_y, double *seconds) {
    svdag_result ps = pipeline(gpu, which);
    if (ps) return ps;
    return dispatch_pipeline(gpu, gpu->pipelines[which], push, push_size, groups_x, groups_y,
                             seconds);
}

/* ---- programs of other headers ----------------------------------------- */

struct svdag_gpu_program {
    svdag_gpu *gpu;
    VkPipeline pipeline;
};

svdag_result svdag_gpu_program_create(svdag_gpu *gpu, const uint32_t *spirv, size_t bytes,
                                      svdag_gpu_program **out) {
    *out = NULL;
    if (!spirv || bytes == 0 || bytes % 4 != 0)
        return fail(gpu, SVDAG_GPU_ERR_INVALID_IMAGE,
                    "SPIR-V code must be a non-empty multiple of 4 bytes");
    svdag_gpu_program *p = calloc(1, sizeof *p);
    if (!p) return fail(gpu, SVDAG_ERR_OUT_OF_MEMORY, "no memory");
    p->gpu = gpu;
    svdag_result s = make_pipeline(gpu, spirv, bytes, &p->pipeline);
    if (s) {
        free(p);
        return s;
    }
    *out = p;
    return SVDAG_OK;
}

svdag_result svdag_gpu_program_dispatch(svdag_gpu_program *p, const void *push, uint32_t push_size,
                                        uint32_t groups_x, uint32_t groups_y, double *out_seconds) {
    if (push_size > PUSH_CONSTANT_BYTES || push_size % 4 != 0)
        return fail(p->gpu, SVDAG_GPU_ERR_INVALID_IMAGE,
                    "push constants: at most %d bytes, a multiple of 4", PUSH_CONSTANT_BYTES);
    if (groups_x == 0 || groups_y == 0 || groups_x > p->gpu->max_groups_x ||
        groups_y > p->gpu->max_groups_x)
        return fail(p->gpu, SVDAG_GPU_ERR_INVALID_IMAGE, "group count outside 1..%u",
                    p->gpu->max_groups_x);
    return dispatch_pipeline(p->gpu, p->pipeline, push, push_size, groups_x, groups_y, out_seconds);
}

void svdag_gpu_program_destroy(svdag_gpu_program *p) {
    if (!p) return;
    vkDeviceWaitIdle(p->gpu->device);
    vkDestroyPipeline(p->gpu->device, p->pipeline, NULL);
    free(p);
}

uint32_t svdag_gpu_max_groups_x(const svdag_gpu *gpu) { return gpu->max_groups_x; }

/* What the shaders read at their push constant `context` (SVDAG_DAG_ADDRESS
 * of svdag_decode.h): the directory summary, the stream and the part,
 * resolved here by the C build of the same decoder. All three structs hold
 * only naturally aligned u32 and u64 members, so this C layout is the
 * std430 layout the shaders declare. */
typedef struct gpu_context {
    svdag_dag dag;
    svdag_stream stream;
    svdag_part part;
} gpu_context;
_Static_assert(sizeof(svdag_dag) == 688 && sizeof(svdag_stream) == 56 && sizeof(svdag_part) == 40,
               "std430 sizes of the shaders' Context block");
_Static_assert(offsetof(gpu_context, stream) == 688 && offsetof(gpu_context, part) == 744,
               "std430 offsets of the shaders' Context block");

static svdag_result make_context(svdag_gpu *gpu, const svdag_gpu_buffer *image,
                                 svdag_gpu_stream stream, uint32_t part, svdag_gpu_buffer **out) {
    gpu_context c;
    memset(&c, 0, sizeof c);
    const unsigned char *bytes = image->mapped;
    c.dag = svdag_dag_load(bytes);
    if (c.dag.status != SVDAG_DEC_OK)
        return fail(gpu, SVDAG_GPU_ERR_INVALID_IMAGE,
                    "the decoder cannot read this image (status %u)", c.dag.status);
    c.stream = svdag_stream_find(bytes, &c.dag, stream.kind, stream.param);
    c.part = svdag_part_load(bytes, &c.dag, part);
    return svdag_gpu_upload(gpu, &c, sizeof c, out);
}

/* Push constants of the query and decode shaders (shaders/svdag_query.comp
 * and svdag_decode.comp declare the same block). */
typedef struct batch_push {
    uint64_t context; /* gpu_context */
    uint64_t image;
    uint64_t input; /* queries (query shader) */
    uint64_t output;
    uint64_t first; /* first element (decode) or query index */
    uint64_t count; /* items of this dispatch */
    uint64_t total; /* items of the whole call (decode) */
    uint32_t stream_kind;
    uint32_t stream_param;
    uint32_t out_channels; /* decode: words per element */
    uint32_t pad;
} batch_push;

/* Splits count items into dispatches of at most max_groups_x groups. */
static svdag_result run_batches(svdag_gpu *gpu, int which, batch_push *push, uint64_t count,
                                double *seconds) {
    uint64_t per = (uint64_t)gpu->max_groups_x * LOCAL_SIZE;
    uint64_t base = push->first;
    for (uint64_t done = 0; done < count;) {
        uint64_t n = count - done < per ? count - done : per;
        push->first = base + done;
        push->count = n;
        svdag_result s = dispatch(gpu, which, push, sizeof *push,
                                  (uint32_t)((n + LOCAL_SIZE - 1) / LOCAL_SIZE), 1, seconds);
        if (s) return s;
        done += n;
    }
    return SVDAG_OK;
}

svdag_result svdag_gpu_run_queries(svdag_gpu *gpu, const svdag_gpu_buffer *image,
                                   svdag_gpu_stream stream, const svdag_gpu_query *queries,
                                   size_t count, svdag_gpu_query_result *out, double *seconds) {
    _Static_assert(sizeof(svdag_gpu_query_result) == 104, "std430 layout of the query shader");
    _Static_assert(sizeof(svdag_gpu_query) == 16, "std430 layout of the query shader");
    if (seconds) *seconds = 0;
    if (count == 0) return SVDAG_OK;
    svdag_gpu_buffer *in = NULL, *res = NULL, *ctx = NULL;
    svdag_result s = make_context(gpu, image, stream, 0, &ctx);
    if (!s) s = svdag_gpu_upload(gpu, queries, (uint64_t)count * sizeof *queries, &in);
    if (!s) s = svdag_gpu_buffer_create(gpu, (uint64_t)count * sizeof *out, &res);
    if (!s) {
        batch_push push = {ctx->address,
                           image->address,
                           in->address,
                           res->address,
                           0,
                           0,
                           count,
                           stream.kind,
                           stream.param,
                           0,
                           0};
        s = run_batches(gpu, PIPELINE_QUERY, &push, count, seconds);
    }
    if (!s) memcpy(out, res->mapped, count * sizeof *out);
    svdag_gpu_buffer_destroy(in);
    svdag_gpu_buffer_destroy(res);
    svdag_gpu_buffer_destroy(ctx);
    return s;
}

svdag_result svdag_gpu_run_decode(svdag_gpu *gpu, const svdag_gpu_buffer *image,
                                  svdag_gpu_stream stream, uint64_t first, uint64_t count,
                                  uint32_t channels, uint32_t *out_channels, uint32_t *out_ok,
                                  double *seconds) {
    if (seconds) *seconds = 0;
    if (count == 0) return SVDAG_OK;
    if (channels < 1 || channels > 16)
        return fail(gpu, SVDAG_GPU_ERR_INVALID_IMAGE, "1 to 16 channels per element");
    svdag_gpu_buffer *res = NULL, *ctx = NULL;
    svdag_result s = make_context(gpu, image, stream, 0, &ctx);
    /* channels words an element, then the ok flags after all of them. */
    if (!s) s = svdag_gpu_buffer_create(gpu, count * 4u * (channels + 1u), &res);
    if (!s) {
        batch_push push = {
            ctx->address, image->address, 0, res->address, first, 0, count, stream.kind,
            stream.param, channels,       0};
        /* The shader indexes the output from the first element of the whole
         * call: pass that base through input. */
        push.input = first;
        s = run_batches(gpu, PIPELINE_DECODE, &push, count, seconds);
    }
    if (!s) {
        const uint32_t *w = res->mapped;
        if (out_channels) memcpy(out_channels, w, (size_t)(count * channels) * 4u);
        if (out_ok) memcpy(out_ok, w + count * channels, (size_t)count * 4u);
    }
    svdag_gpu_buffer_destroy(res);
    svdag_gpu_buffer_destroy(ctx);
    return s;
}

/* Push constants of shaders/svdag_render.comp. */
typedef struct render_push {
    uint64_t context; /* gpu_context */
    uint64_t image;
    uint64_t out_rgba32f;
    uint64_t out_rgba8;
    uint64_t out_index;
    float eye[3], forward[3], right[3], up[3], light[3];
    uint32_t width, height, max_steps;
    uint32_t part, stream_kind, stream_param;
} render_push;

svdag_result svdag_gpu_render(svdag_gpu *gpu, const svdag_gpu_buffer *image, uint32_t part,
                              svdag_gpu_stream stream, const svdag_gpu_camera *cam,
                              float *out_rgba32f, uint8_t *out_rgba8, uint64_t *out_index,
                              double *seconds) {
    _Static_assert(sizeof(render_push) <= PUSH_CONSTANT_BYTES, "push constant limit");
    if (seconds) *seconds = 0;
    uint64_t pixels = (uint64_t)cam->width * cam->height;
    if (pixels == 0) return SVDAG_OK;
    svdag_gpu_buffer *res = NULL, *ctx = NULL;
    svdag_result s = make_context(gpu, image, stream, part, &ctx);
    if (!s) s = svdag_gpu_buffer_create(gpu, pixels * (16u + 4u + 8u), &res);
    if (s) {
        svdag_gpu_buffer_destroy(ctx);
        return s;
    }
    render_push push;
    memset(&push, 0, sizeof push);
    push.context = ctx->address;
    push.image = image->address;
    push.out_index = res->address;
    push.out_rgba32f = res->address + pixels * 8u;
    push.out_rgba8 = res->address + pixels * 24u;
    memcpy(push.eye, cam->eye, sizeof push.eye);
    memcpy(push.forward, cam->forward, sizeof push.forward);
    memcpy(push.right, cam->right, sizeof push.right);
    memcpy(push.up, cam->up, sizeof push.up);
    memcpy(push.light, cam->light, sizeof push.light);
    push.width = cam->width;
    push.height = cam->height;
    push.max_steps = cam->max_steps;
    push.part = part;
    push.stream_kind = stream.kind;
    push.stream_param = stream.param;
    s = dispatch(gpu, PIPELINE_RENDER, &push, sizeof push,
                 (cam->width + RENDER_TILE - 1) / RENDER_TILE,
                 (cam->height + RENDER_TILE - 1) / RENDER_TILE, seconds);
    if (!s) {
        const uint8_t *base = res->mapped;
        if (out_index) memcpy(out_index, base, (size_t)pixels * 8u);
        if (out_rgba32f) memcpy(out_rgba32f, base + pixels * 8u, (size_t)pixels * 16u);
        if (out_rgba8) memcpy(out_rgba8, base + pixels * 24u, (size_t)pixels * 4u);
    }
    svdag_gpu_buffer_destroy(res);
    svdag_gpu_buffer_destroy(ctx);
    return s;
}
