#include "world/checkpoint.hpp"
#include "rigid/contacts.hpp"

namespace splatsim::rigid {

void ContactStepper::checkpoint(Checkpoint& c) {
  c.vector("warm_contacts", previous_);
  c.vector("warm_contact_points", previous_local_);
  c.vector("warm_limits", previous_limits_);
}

}  // namespace splatsim::rigid
