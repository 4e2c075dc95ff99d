// The ~run_protocol action's messages, with the one name they cannot keep in C++.
//
// The message vibrobed/ProtocolStep and the core's scene type vibrobed::ProtocolStep
// (core/scene.hpp) would both be `vibrobed::ProtocolStep`, and a translation unit that sees
// both does not compile. Included through this header (before any other include of the
// generated vibrobed/ProtocolStep.h), the message's typedef is `vibrobed::ProtocolStepMsg`;
// its template `vibrobed::ProtocolStep_<Alloc>`, its ROS type name "vibrobed/ProtocolStep"
// and its MD5 sum are unchanged.
#pragma once

#ifdef VIBROBED_MESSAGE_PROTOCOLSTEP_H
#error "include vibrobed/ros/protocol_msgs.hpp before vibrobed/ProtocolStep.h"
#endif

#define ProtocolStep ProtocolStepMsg
#include "vibrobed/ProtocolStep.h"
#include "vibrobed/RunProtocolAction.h"
#undef ProtocolStep
