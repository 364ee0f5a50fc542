// The registered agent kinds, one line each: METARL_AGENT_KIND(f) names the function
// `AgentKindEntry f();` that the kind's own folder defines. Included only by kind_registry.cpp.
METARL_AGENT_KIND(rl2_kind)
METARL_AGENT_KIND(predictive_kind)
METARL_AGENT_KIND(no_kl_kind)
METARL_AGENT_KIND(joint_rl_kind)
