// Writing scenes: the resolved Scene with every key, as the table writes it.
#include "scene_internal.hpp"

namespace fsi {

Json to_json(const Scene& s) { return scene_detail::write_object(scene_detail::scene_table(), s); }

}  // namespace fsi
