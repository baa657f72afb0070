#include "view/page.hpp"

#include "core/error.hpp"

// The viewer's build output, embedded by the assembler (paths from CMake:
// COADM_VIEWER_JS, COADM_VIEWER_HTML).
#define COADM_STR2(x) #x
#define COADM_STR(x) COADM_STR2(x)
#define COADM_EMBED(name, path)                                   \
  __asm__(".section .rodata\n"                                    \
          ".global " #name "_begin\n"                             \
          ".balign 16\n" #name "_begin:\n"                        \
          ".incbin \"" path "\"\n"                                \
          ".global " #name "_end\n" #name "_end:\n"               \
          ".byte 0\n"                                             \
          ".previous\n");                                         \
  extern "C" const char name##_begin[];                           \
  extern "C" const char name##_end[];

COADM_EMBED(coadm_viewer_js, COADM_STR(COADM_VIEWER_JS))
COADM_EMBED(coadm_viewer_html, COADM_STR(COADM_VIEWER_HTML))

namespace coadm::view {

namespace {

// Text inside <script>: "</" would end the element (JSON and JS both read
// "<\/" as "</").
std::string script_safe(std::string_view text) {
  std::string out;
  out.reserve(text.size() + 16);
  for (size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '<' && i + 1 < text.size() && text[i + 1] == '/') {
      out += "<\\/";
      ++i;
    } else {
      out += text[i];
    }
  }
  return out;
}

std::string fill(std::string_view data_block, std::string_view script_block) {
  std::string page(page_template());
  const auto put = [&page](std::string_view marker, std::string_view with) {
    const size_t at = page.find(marker);
    COADM_CHECK(at != std::string::npos, "viewer page template without its marker");
    page.replace(at, marker.size(), with);
  };
  put("<!--COADM_DATA-->", data_block);
  put("<!--COADM_SCRIPT-->", script_block);
  return page;
}

}  // namespace

std::string_view viewer_script() {
  return {coadm_viewer_js_begin, static_cast<size_t>(coadm_viewer_js_end - coadm_viewer_js_begin)};
}

std::string_view page_template() {
  return {coadm_viewer_html_begin, static_cast<size_t>(coadm_viewer_html_end - coadm_viewer_html_begin)};
}

std::string inline_page(std::string_view data_json) {
  return fill("<script>window.COADM_VIEW_DATA = " + script_safe(data_json) + ";</script>",
              "<script>" + script_safe(viewer_script()) + "</script>");
}

std::string served_page() { return fill("", "<script src=\"viewer.js\"></script>"); }

}  // namespace coadm::view
