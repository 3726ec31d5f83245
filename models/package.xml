<?xml version="1.0"?>
<package format="2">
  <name>stc_drake</name>
  <version>0.1.0</version>
  <description>
    The reference differential-drive mobile manipulator of stc-drake: a trunk
    with two driven wheels and a passive caster, and a three-joint arm.
  </description>
  <maintainer email="stc-drake@users.noreply.github.com">stc-drake</maintainer>
  <license>BSD-3-Clause</license>
</package>
