#pragma once
// What a task says to every designer beyond its description (synth::task_in_words, issue 15): one sentence group
// per scene element, keyed by the element kind's name (models::SceneElementKind::name), and one per success
// kind, keyed by its name (exec::SuccessKind::name). A designer is given the conversation and nothing else, so
// whatever a designer may use of a scene or a criterion is said here. Adding a scene element or a success kind
// the designers should know of: one entry in the maps of task_words.cpp; task_in_words loops over them.

#include <functional>
#include <map>
#include <string>

#include "exec/task_spec.h"
#include "models/scene.h"

namespace mcv::synth {

using SceneElementWords = std::function<std::string(const models::SceneElement&, const exec::TaskSpec&)>;
using CriterionWords = std::function<std::string(const exec::TaskSpec&)>;

// Scene element kind name -> its sentences ("Scene: ...\n" lines); kinds not listed say nothing.
const std::map<std::string, SceneElementWords>& scene_element_words();
// Success kind name -> its "Success criterion (kind): ...\n" sentence(s); kinds not listed say nothing.
const std::map<std::string, CriterionWords>& criterion_words();

}  // namespace mcv::synth
