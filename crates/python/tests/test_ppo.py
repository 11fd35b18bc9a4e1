"""A plain PPO loop in Python (cleanrl's continuous-action PPO, on the venv's torch) learns
on the vector environment: the walk's mean episode reward rises within a fixed budget of
150 iterations of 16 x 64 samples (153,600 samples), with fixed seeds."""

from __future__ import annotations

import time

import numpy as np
import torch
from torch import nn

import deepmimic_rs

SEED = 1
NUM_ENVS = 16
STEPS_PER_ROLLOUT = 64
ITERATIONS = 150
EPISODE_SECS = 2.0
GAMMA, LAMBDA = 0.95, 0.95
EPOCHS, MINIBATCHES = 4, 4
CLIP = 0.2
# The trainer's `fast` preset (docs/USAGE.md): its learning rates, clip and noise.
ACTOR_LR, CRITIC_LR = 1e-4, 5e-4
GRAD_CLIP = 1.0
INIT_STD = 0.05


class RunningNorm:
    """Observation normaliser: running mean and variance (Welford over batches)."""

    def __init__(self, dim: int) -> None:
        self.mean = np.zeros(dim)
        self.var = np.ones(dim)
        self.count = 1e-4

    def update(self, x: np.ndarray) -> None:
        m, v, n = x.mean(0), x.var(0), x.shape[0]
        delta, total = m - self.mean, self.count + n
        self.mean = self.mean + delta * n / total
        self.var = (self.var * self.count + v * n + delta**2 * self.count * n / total) / total
        self.count = total

    def __call__(self, x: np.ndarray) -> torch.Tensor:
        z = (x - self.mean) / np.sqrt(self.var + 1e-8)
        return torch.as_tensor(np.clip(z, -10, 10), dtype=torch.float32)


def mlp(inputs: int, outputs: int, last_gain: float) -> nn.Sequential:
    layers = [nn.Linear(inputs, 256), nn.Tanh(), nn.Linear(256, 256), nn.Tanh(), nn.Linear(256, outputs)]
    for layer in layers:
        if isinstance(layer, nn.Linear):
            nn.init.orthogonal_(layer.weight, np.sqrt(2))
            nn.init.zeros_(layer.bias)
    nn.init.orthogonal_(layers[-1].weight, last_gain)
    return nn.Sequential(*layers)


class Agent(nn.Module):
    def __init__(self, obs_dim: int, act_dim: int) -> None:
        super().__init__()
        self.critic = mlp(obs_dim, 1, 1.0)
        self.actor = mlp(obs_dim, act_dim, 0.01)
        self.log_std = nn.Parameter(torch.full((act_dim,), float(np.log(INIT_STD))))

    def dist(self, obs: torch.Tensor) -> torch.distributions.Normal:
        return torch.distributions.Normal(self.actor(obs), self.log_std.exp())


def evaluate(envs, agent: Agent, norm: RunningNorm, offset, scale) -> float:
    """Mean return of every environment's first episode under the mean action, from the
    same starts (reset with one seed)."""
    obs, _ = envs.reset(seed=1000)
    total = np.zeros(envs.num_envs)
    alive = np.ones(envs.num_envs, dtype=bool)
    while alive.any():
        with torch.no_grad():
            u = agent.actor(norm(obs)).numpy()
        obs, rewards, terminated, truncated, _ = envs.step((offset + scale * u).astype(np.float32))
        total += rewards * alive
        alive &= ~(terminated | truncated)
    return float(total.mean())


def test_ppo_raises_the_walks_mean_episode_reward(walk_run):
    torch.manual_seed(SEED)
    torch.set_num_threads(1)
    envs = deepmimic_rs.make_vec_env(
        walk_run, num_envs=NUM_ENVS, threads=2, seed=SEED, time_limit_secs=EPISODE_SECS
    )
    obs_dim = envs.single_observation_space.shape[0]
    act_dim = envs.single_action_space.shape[0]
    # The policy acts in the trainer's normalised units u: action = offset + scale * u.
    offset, scale = envs.action_offset, envs.action_scale
    agent = Agent(obs_dim, act_dim)
    actor_params = [*agent.actor.parameters(), agent.log_std]
    actor_opt = torch.optim.Adam(actor_params, lr=ACTOR_LR)
    critic_opt = torch.optim.Adam(agent.critic.parameters(), lr=CRITIC_LR)
    norm = RunningNorm(obs_dim)
    started = time.monotonic()
    obs, _ = envs.reset(seed=SEED)
    norm.update(obs)
    before = evaluate(envs, agent, norm, offset, scale)
    obs, _ = envs.reset(seed=SEED)

    T, N = STEPS_PER_ROLLOUT, NUM_ENVS
    for it in range(ITERATIONS):
        buf_obs = torch.zeros(T, N, obs_dim)
        buf_act = torch.zeros(T, N, act_dim)
        buf_logp = torch.zeros(T, N)
        buf_val = torch.zeros(T + 1, N)
        buf_rew = torch.zeros(T, N)
        buf_nonterminal = torch.zeros(T, N)
        buf_boot = torch.zeros(T, N)  # the value of a truncated episode's last observation
        raw = []
        for t in range(T):
            x = norm(obs)
            raw.append(obs)
            with torch.no_grad():
                d = agent.dist(x)
                u = d.sample()
                buf_logp[t] = d.log_prob(u).sum(-1)
                buf_val[t] = agent.critic(x)[:, 0]
            buf_obs[t], buf_act[t] = x, u
            obs, rewards, terminated, truncated, info = envs.step(
                (offset + scale * u.numpy()).astype(np.float32)
            )
            buf_rew[t] = torch.as_tensor(rewards, dtype=torch.float32)
            done = terminated | truncated
            buf_nonterminal[t] = torch.as_tensor(~done, dtype=torch.float32)
            for i in np.flatnonzero(truncated & ~terminated):
                with torch.no_grad():
                    final = norm(info["final_obs"][i][None, :])
                    buf_boot[t, i] = agent.critic(final)[0, 0]
        with torch.no_grad():
            buf_val[T] = agent.critic(norm(obs))[:, 0]
        norm.update(np.concatenate(raw))
        if it % 25 == 0 or it == ITERATIONS - 1:
            print(f"ppo: iteration {it}: reward per step {buf_rew.mean():.3f}, episode ends {int((1 - buf_nonterminal).sum())}, std {agent.log_std.exp().mean():.3f}")
        # GAE; an episode cut by the time limit bootstraps from its last observation's value.
        adv = torch.zeros(T, N)
        last = torch.zeros(N)
        for t in reversed(range(T)):
            next_v = buf_val[t + 1] * buf_nonterminal[t] + buf_boot[t]
            delta = buf_rew[t] + GAMMA * next_v - buf_val[t]
            last = delta + GAMMA * LAMBDA * buf_nonterminal[t] * last
            adv[t] = last
        ret = adv + buf_val[:T]
        b_obs, b_act = buf_obs.reshape(T * N, -1), buf_act.reshape(T * N, -1)
        b_logp, b_adv, b_ret = buf_logp.reshape(-1), adv.reshape(-1), ret.reshape(-1)
        size = (T * N) // MINIBATCHES
        for _ in range(EPOCHS):
            perm = torch.randperm(T * N)
            for k in range(MINIBATCHES):
                idx = perm[k * size:(k + 1) * size]
                d = agent.dist(b_obs[idx])
                ratio = (d.log_prob(b_act[idx]).sum(-1) - b_logp[idx]).exp()
                a = b_adv[idx]
                a = (a - a.mean()) / (a.std() + 1e-8)
                pg = -torch.min(ratio * a, ratio.clamp(1 - CLIP, 1 + CLIP) * a).mean()
                v = ((agent.critic(b_obs[idx])[:, 0] - b_ret[idx]) ** 2).mean()
                actor_opt.zero_grad()
                critic_opt.zero_grad()
                (pg + v).backward()
                nn.utils.clip_grad_norm_(actor_params, GRAD_CLIP)
                nn.utils.clip_grad_norm_(agent.critic.parameters(), GRAD_CLIP)
                actor_opt.step()
                critic_opt.step()
    after = evaluate(envs, agent, norm, offset, scale)
    elapsed = time.monotonic() - started
    print(f"ppo: mean episode reward {before:.2f} -> {after:.2f} in {ITERATIONS * T * N} samples, {elapsed:.0f} s")
    # Measured on this project's 2-core machine: 20.5 -> 36.0 of the 60 a 2 s episode can
    # reach (episodes that fall end early), in 45 s with the CPU to itself.
    assert after > before + 8.0
