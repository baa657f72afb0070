// The viewer page: the bundle of viewer/ (three.js included), built by the
// project's build and embedded in the binary, so `coadm view` needs no
// files and no network at run time.
#pragma once

#include <string>
#include <string_view>

namespace coadm::view {

// The bundled script (viewer.js) and the page template (index.html).
std::string_view viewer_script();
std::string_view page_template();

// One self-contained page: the script and the data (JSON text) inlined.
std::string inline_page(std::string_view data_json);
// The page a server sends: the script and the data fetched beside it
// (viewer.js, data.json).
std::string served_page();

}  // namespace coadm::view
