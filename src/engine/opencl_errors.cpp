#include "engine/opencl.hpp"

namespace clshade::detail {

const char* cl_error_name(cl_int code) noexcept {
    switch (code) {
#define CLS_CASE(x) case x: return #x;
        CLS_CASE(CL_DEVICE_NOT_FOUND)
        CLS_CASE(CL_DEVICE_NOT_AVAILABLE)
        CLS_CASE(CL_COMPILER_NOT_AVAILABLE)
        CLS_CASE(CL_MEM_OBJECT_ALLOCATION_FAILURE)
        CLS_CASE(CL_OUT_OF_RESOURCES)
        CLS_CASE(CL_OUT_OF_HOST_MEMORY)
        CLS_CASE(CL_BUILD_PROGRAM_FAILURE)
        CLS_CASE(CL_MAP_FAILURE)
        CLS_CASE(CL_INVALID_VALUE)
        CLS_CASE(CL_INVALID_DEVICE)
        CLS_CASE(CL_INVALID_CONTEXT)
        CLS_CASE(CL_INVALID_COMMAND_QUEUE)
        CLS_CASE(CL_INVALID_HOST_PTR)
        CLS_CASE(CL_INVALID_MEM_OBJECT)
        CLS_CASE(CL_INVALID_BUILD_OPTIONS)
        CLS_CASE(CL_INVALID_PROGRAM)
        CLS_CASE(CL_INVALID_PROGRAM_EXECUTABLE)
        CLS_CASE(CL_INVALID_KERNEL_NAME)
        CLS_CASE(CL_INVALID_KERNEL)
        CLS_CASE(CL_INVALID_ARG_INDEX)
        CLS_CASE(CL_INVALID_ARG_VALUE)
        CLS_CASE(CL_INVALID_ARG_SIZE)
        CLS_CASE(CL_INVALID_KERNEL_ARGS)
        CLS_CASE(CL_INVALID_WORK_DIMENSION)
        CLS_CASE(CL_INVALID_WORK_GROUP_SIZE)
        CLS_CASE(CL_INVALID_WORK_ITEM_SIZE)
        CLS_CASE(CL_INVALID_GLOBAL_OFFSET)
        CLS_CASE(CL_INVALID_EVENT_WAIT_LIST)
        CLS_CASE(CL_INVALID_BUFFER_SIZE)
        CLS_CASE(CL_INVALID_GLOBAL_WORK_SIZE)
#undef CLS_CASE
    case -1001: return "CL_PLATFORM_NOT_FOUND_KHR";
    default: return "unknown OpenCL error";
    }
}

std::string describe(const cl::Error& e) {
    return std::string(e.what()) + " failed: " + cl_error_name(e.err()) + " (" +
           std::to_string(e.err()) + ")";
}

} // namespace clshade::detail
